"""`megafc motor-test N PCT SECONDS --connect URL`: spin one motor briefly (props off!).

MAV_CMD_DO_MOTOR_TEST (the command MAVProxy's `motortest` sends): motor N (1-4, the M numbers
of docs/conventions.md) at PCT percent of the 1000-2000 us range for SECONDS. The vehicle refuses
while armed, with the receiver throttle up, above MOT_TEST_MAX percent or without a ground
station heartbeat; it stops the motor at the timeout, when the heartbeats stop (this tool sends
them), and on any arming attempt. After the run the tool checks SERVO_OUTPUT_RAW reads 1000 us
on every output. `--count K` runs motors N..N+K-1 one after the other.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from megafc.tools.common import add_connect_args
from megafc.tools.gcs import EXIT_OK, EXIT_REFUSED, accepted, mav, open_gcs, refusal, usage_error

OFF_US = 1000


def run(args: argparse.Namespace) -> int:
    word = "motor-test"
    if not 1 <= args.motor <= 4:
        return usage_error(word, f"motor must be 1..4, got {args.motor}")
    if args.pwm:
        if not 1000 <= args.throttle <= 2000:
            return usage_error(word, f"--pwm value must be 1000..2000 us, got {args.throttle:g}")
    elif not 0 <= args.throttle <= 100:
        return usage_error(word, f"throttle must be 0..100 %, got {args.throttle:g}")
    if not 0 < args.seconds <= 30:
        return usage_error(word, f"seconds must be in (0, 30], got {args.seconds:g}")
    if args.count < 1 or args.motor + args.count - 1 > 4:
        return usage_error(word, f"--count {args.count} runs past motor 4")
    gcs = open_gcs(args)
    if gcs is None:
        return 2
    console = Console(stderr=True)
    try:
        if not args.json and console.is_terminal:
            console.print("[bold yellow]Motor test: propellers off.[/]")
        ack, texts = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, args.motor, 1 if args.pwm else 0,
                                 args.throttle, args.seconds, args.count, 0)
        if not accepted(ack):
            return refusal(word, ack, texts, args.json)
        total = args.seconds * args.count
        peak = [0, 0, 0, 0]
        start = time.monotonic()
        show = not args.json and console.is_terminal
        with Progress(TextColumn("[bold]motor test"), BarColumn(), TextColumn("{task.fields[out]}"),
                      TimeRemainingColumn(), console=console, disable=not show) as bar:
            task = bar.add_task("run", total=total, out="")
            while time.monotonic() - start < total + 0.5:
                out = gcs.servo_outputs(timeout=0.5)
                if out is not None:
                    peak = [max(a, b) for a, b in zip(peak, out, strict=True)]
                    bar.update(task, completed=min(total, time.monotonic() - start),
                               out=" ".join(f"M{i + 1} {v}" for i, v in enumerate(out)))
        # after the timeout every output must be back at 1000 us
        final = None
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            final = gcs.servo_outputs(timeout=1.0)
            if final is not None and all(v == OFF_US for v in final):
                break
        ended = [t for t in gcs.texts if t.startswith("Motor test ended")]
        ok = final is not None and all(v == OFF_US for v in final)
        result = {"command": word, "result": "ACCEPTED", "motor": args.motor,
                  "count": args.count, "throttle": args.throttle,
                  "unit": "us" if args.pwm else "percent", "seconds": args.seconds,
                  "peak_us": peak, "final_us": list(final) if final else None,
                  "stopped": ok, "texts": ended}
        if args.json:
            print(json.dumps(result))
        elif ok:
            print(f"{word}: motor {args.motor}"
                  + (f"..{args.motor + args.count - 1}" if args.count > 1 else "")
                  + f" ran (peak {max(peak)} us) for {args.seconds:g} s; all outputs back at "
                    f"{OFF_US} us")
        else:
            print(f"{word}: outputs not back at {OFF_US} us: {final}", file=sys.stderr)
        return EXIT_OK if ok else EXIT_REFUSED
    finally:
        gcs.close()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("motor-test", help="spin one motor briefly (MAV_CMD_DO_MOTOR_TEST)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("motor", type=int, help="motor number 1..4")
    p.add_argument("throttle", type=float, help="percent of 1000..2000 us (or us with --pwm)")
    p.add_argument("seconds", type=float, help="run time per motor, at most 30 s")
    p.add_argument("--pwm", action="store_true", help="throttle is a pulse width in us")
    p.add_argument("--count", type=int, default=1, help="run motors N..N+COUNT-1 in turn")
    add_connect_args(p)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
