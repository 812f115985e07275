"""`megafc calibrate gyro|level|accel --connect URL`: the board's sensor calibrations.

  gyro   gyro bias (board still, any attitude), 2 s
  level  gyro bias + level trims ACC_TRIM_X/Y (board level and still), 2 s
  accel  six-position accelerometer calibration: offsets ACC_OFS_*, scales ACC_SCL_* and the
         level trims, saved to the EEPROM by the board. It asks for each position in turn --
         level, left side down, right side down, nose down, nose up, on its back -- and you
         press Enter once the vehicle rests there (`--auto S`: answer S seconds after each
         request, for scripts and the SIL's `--pilot accelcal`). The same protocol as
         MAVProxy's `accelcal` and QGroundControl's accelerometer page.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from rich.console import Console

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
)
from megafc.tools.prompt import no_terminal, wait_enter

ACCELCAL_VEHICLE_POS = mav.MAV_CMD_ACCELCAL_VEHICLE_POS
POS_SUCCESS, POS_FAILED = mav.ACCELCAL_VEHICLE_POS_SUCCESS, mav.ACCELCAL_VEHICLE_POS_FAILED
POSITIONS = {1: "level", 2: "on its LEFT side", 3: "on its RIGHT side", 4: "nose DOWN",
             5: "nose UP", 6: "on its BACK"}
ACC_PARAMS = ("ACC_OFS_X", "ACC_OFS_Y", "ACC_OFS_Z", "ACC_SCL_X", "ACC_SCL_Y", "ACC_SCL_Z",
              "ACC_TRIM_X", "ACC_TRIM_Y")
STEP_TIMEOUT_S = 70.0  # the board gives up after 60 s without an answer


def _simple(gcs: Gcs, args: argparse.Namespace, which: str) -> int:
    params = (1, 0, 0, 0, 0, 0, 0) if which == "gyro" else (0, 0, 0, 0, 2, 0, 0)
    ack, texts = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, *params)
    if not accepted(ack):
        return refusal(f"calibrate {which}", ack, texts, args.json)
    done = ("Gyro calibrated",) if which == "gyro" else ("Level calibrated",
                                                           "Level calibration failed")
    text = next((t for t in texts if t.startswith(done)), None) or gcs.wait_text(done, 15.0)
    ok = text is not None and "failed" not in text
    if args.json:
        print(json.dumps({"command": f"calibrate {which}", "result": "DONE" if ok else "FAILED",
                          "text": text}))
    else:
        print(f"calibrate {which}: {text or 'no result within 15 s'}",
              file=sys.stdout if ok else sys.stderr)
    return EXIT_OK if ok else EXIT_REFUSED


def _wait_enter(gcs: Gcs, auto: float | None) -> None:
    if auto is not None:
        gcs.pump(auto)
    else:
        wait_enter(gcs)


def _accel(gcs: Gcs, args: argparse.Namespace, console: Console) -> int:
    word = "calibrate accel"
    if args.auto is None:
        err = no_terminal(word, "needs a terminal to press Enter, or --auto SECONDS")
        if err is not None:
            return err
    ack, texts = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    if not accepted(ack):
        return refusal(word, ack, texts, args.json)
    done: list[int] = []
    result: dict[str, Any] = {"command": word}

    def is_request(m: Any) -> bool:
        return m.get_type() == "COMMAND_LONG" and m.command == ACCELCAL_VEHICLE_POS

    while True:
        m = gcs.wait(lambda m: is_request(m) and int(m.param1) not in done, STEP_TIMEOUT_S)
        if m is None:
            result.update(result="FAILED", reason="no position request from the board")
            break
        pos = int(m.param1)
        if pos in POSITIONS:
            if not args.json:
                console.rule(f"[bold]{len(done) + 1}/6")
                console.print(f"Place the vehicle [bold cyan]{POSITIONS[pos]}[/], keep it still"
                              + (", then press Enter." if args.auto is None else
                                 f" (answering in {args.auto:g} s)."))
            _wait_enter(gcs, args.auto)
            ack, _ = gcs.command(ACCELCAL_VEHICLE_POS, pos)
            if not accepted(ack):
                result.update(result="FAILED", reason=f"position {pos} not accepted")
                break
            done.append(pos)
            if not args.json:
                console.print("  sampling...")
            continue
        ok = pos == POS_SUCCESS
        gcs.pump(0.5)
        reason = next((t for t in reversed(gcs.texts) if t.startswith("Accel cal")), None)
        result.update(result="DONE" if ok else "FAILED", text=reason)
        if ok:
            result["params"] = {n: gcs.param(n) for n in ACC_PARAMS}
        break
    if args.json:
        print(json.dumps(result))
    elif result["result"] == "DONE":
        p = result["params"]
        fmt = " ".join(f"{n}={p[n]:.4f}" for n in ACC_PARAMS if p.get(n) is not None)
        print(f"{word}: {result['text']}; {fmt}")
    else:
        print(f"{word}: FAILED ({result.get('text') or result.get('reason')})", file=sys.stderr)
    return EXIT_OK if result["result"] == "DONE" else EXIT_REFUSED


def run(args: argparse.Namespace) -> int:
    gcs = open_gcs(args)
    if gcs is None:
        return EXIT_USAGE
    console = Console(stderr=True)
    t0 = time.monotonic()
    try:
        if args.what == "accel":
            return _accel(gcs, args, console)
        return _simple(gcs, args, args.what)
    finally:
        if args.verbose:
            console.print(f"({time.monotonic() - t0:.1f} s)")
        gcs.close()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="gyro, level or six-position accelerometer calibration",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("what", choices=("gyro", "level", "accel"))
    add_connect_args(p)
    p.add_argument("--auto", type=float, default=None, metavar="S",
                   help="accel: answer each position request after S seconds (no Enter)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--verbose", action="store_true", help="print the time taken")
    p.set_defaults(func=run)
