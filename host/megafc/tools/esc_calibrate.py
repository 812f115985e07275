"""`megafc esc-calibrate --connect URL`: teach the ESCs the throttle range (max, then min).

PROPELLERS OFF. With the board on USB and the motor battery disconnected:
  1. the tool asks you to type "props off" (or pass --props-off in a script);
  2. it asks the vehicle (PREFLIGHT_CALIBRATION param7 = 1); the vehicle refuses while armed, with
     the receiver throttle above low or without a ground-station heartbeat, and otherwise answers
     with a confirmation number; the tool confirms with it (param6), and only then do the outputs
     go to the high pulse (ESC_LIMIT, 2000 us by default);
  3. connect the battery: the ESCs beep (top of the range learned); press Enter (or wait
     --high-seconds); the outputs go to 1000 us, the ESCs beep again (bottom learned);
  4. the vehicle ends the procedure 4 s later.
The high pulse never lasts more than 30 s (then 1000 us), and the vehicle drops to 1000 us when
this tool stops sending heartbeats (3 s), on an arming attempt, or when the receiver throttle is
raised. Ctrl-C (or SIGTERM) sends an abort (1000 us at once).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from types import FrameType

from rich.console import Console
from rich.panel import Panel

from megafc.tools.common import add_connect_args
from megafc.tools.gcs import (
    EXIT_OK,
    EXIT_REFUSED,
    EXIT_USAGE,
    Gcs,
    accepted,
    mav,
    open_gcs,
    refusal,
    usage_error,
)
from megafc.tools.prompt import no_terminal, wait_enter

OFF_US = 1000
HIGH_MAX_S = 30.0
LOW_S = 4.0


def _terminated(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt  # SIGTERM (a supervisor, `kill`): the same abort as Ctrl-C


def _abort(gcs: Gcs) -> tuple[int, ...] | None:
    gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, -1, 1, retries=1)
    return gcs.servo_outputs(timeout=1.0)


def run(args: argparse.Namespace) -> int:
    word = "esc-calibrate"
    console = Console(stderr=True)
    if not args.props_off:
        err = no_terminal(word, "needs the typed confirmation on a terminal, or --props-off")
        if err is not None:
            return err
        console.print(Panel("[bold red]REMOVE ALL PROPELLERS.[/]\nBoard on USB, motor battery "
                            "disconnected. The motors will get full-throttle pulses.",
                            title="ESC calibration"))
        answer = input('Type "props off" to continue: ').strip().lower()
        if answer != "props off":
            return usage_error(word, "not confirmed; nothing sent")
    gcs = open_gcs(args)
    if gcs is None:
        return EXIT_USAGE
    signal.signal(signal.SIGTERM, _terminated)
    say = (lambda s: None) if args.json else (lambda s: console.print(s))
    phase = "request"
    heard = len(gcs.texts)  # texts from before this procedure do not end it
    try:
        ack, texts = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, 0, 1,
                                 retries=0, timeout=3.0)
        if not accepted(ack):
            return refusal(word, ack, texts, args.json)
        nonce = ack.result_param2
        phase = "confirm"
        ack, texts = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, nonce, 1,
                                 retries=0, timeout=3.0)
        if not accepted(ack):
            return refusal(word, ack, texts, args.json)
        phase = "high"
        high = gcs.servo_outputs(timeout=1.0)
        say(f"[bold]High pulse {high[0] if high else '?'} us on all outputs.[/] Connect the "
            "battery now; when the ESCs have beeped, press Enter"
            + (f" (or wait {args.high_seconds:g} s)" if args.high_seconds else "") + ".")
        def end_text() -> str | None:
            """The vehicle's own end of this procedure (link lost, arming attempt, ...)."""
            return next((t for t in gcs.texts[heard:] if t.startswith("ESC cal ended")), None)

        wait_enter(gcs, args.high_seconds if args.high_seconds else HIGH_MAX_S,
                   stop=lambda: end_text() is not None)
        why = end_text()
        if why is not None:
            if args.json:
                print(json.dumps({"command": word, "result": "ENDED", "reason": why}))
            else:
                print(f"{word}: ENDED by the vehicle ({why})", file=sys.stderr)
            return EXIT_REFUSED
        phase = "low"
        ack, texts = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, nonce, 1,
                                 retries=0, timeout=3.0)
        if not accepted(ack) and not any("low pulse" in t for t in gcs.texts):
            return refusal(word, ack, texts, args.json)
        say("Low pulse 1000 us: the ESCs store the range (second beeps).")
        done = gcs.wait_text(("ESC cal ended",), LOW_S + 3.0)
        final = gcs.servo_outputs(timeout=1.0)
        ok = done is not None and "done" in done and final is not None and \
            all(v == OFF_US for v in final)
        if args.json:
            print(json.dumps({"command": word, "result": "DONE" if ok else "FAILED",
                              "high_us": list(high) if high else None,
                              "final_us": list(final) if final else None, "text": done}))
        elif ok:
            print(f"{word}: done (high {high[0] if high else '?'} us, then {OFF_US} us); "
                  "motors at 1000 us")
        else:
            print(f"{word}: ended without confirmation ({done}); outputs {final}",
                  file=sys.stderr)
        return EXIT_OK if ok else EXIT_REFUSED
    except KeyboardInterrupt:
        final = _abort(gcs) if phase in ("high", "low", "confirm") else None
        print(f"{word}: aborted; outputs {list(final) if final else 'unknown'}", file=sys.stderr)
        return 130
    finally:
        gcs.close()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("esc-calibrate", help="ESC throttle-range calibration (props off!)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_connect_args(p)
    p.add_argument("--props-off", action="store_true",
                   help="confirm that the propellers are off (instead of typing it)")
    p.add_argument("--high-seconds", type=float, default=None,
                   help="go to the low pulse after this long instead of waiting for Enter")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
