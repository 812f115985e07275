"""`megafc reboot --connect URL`: restart the board (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN 1).

Refused while armed. The board restarts through its watchdog (the SIL boots the flight core
again) and the tool waits for it to come back: the "megafc booted" STATUSTEXT. The USB serial
port stays open across the reset (the watchdog does not touch the USB chip).
"""

from __future__ import annotations

import argparse
import json
import time

from megafc.tools.common import add_connect_args
from megafc.tools.gcs import EXIT_OK, EXIT_REFUSED, accepted, mav, open_gcs, refusal


def run(args: argparse.Namespace) -> int:
    gcs = open_gcs(args)
    if gcs is None:
        return 2
    try:
        t0 = time.monotonic()
        ack, texts = gcs.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1, retries=0,
                                 timeout=3.0)
        if not accepted(ack):
            return refusal("reboot", ack, texts, args.json)
        back = None
        if not args.no_wait:
            back = next((t for t in texts if t.startswith("megafc booted")), None) or \
                gcs.wait_text(("megafc booted",), args.wait)
        took = time.monotonic() - t0
        if args.json:
            print(json.dumps({"command": "reboot", "result": "ACCEPTED",
                              "back": back is not None or args.no_wait,
                              "seconds": round(took, 2)}))
        elif args.no_wait:
            print("reboot: ACCEPTED")
        elif back is not None:
            print(f"reboot: ACCEPTED, board back after {took:.1f} s")
        else:
            print(f"reboot: ACCEPTED, but no boot message within {args.wait:g} s")
        return EXIT_OK if back is not None or args.no_wait else EXIT_REFUSED
    finally:
        gcs.close()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reboot", help="restart the board (disarmed only)", description=__doc__)
    add_connect_args(p)
    p.add_argument("--no-wait", action="store_true", help="do not wait for the board to return")
    p.add_argument("--wait", type=float, default=10.0, help="seconds to wait for it (default 10)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
