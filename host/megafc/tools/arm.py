"""`megafc arm` / `megafc disarm --connect URL`: MAV_CMD_COMPONENT_ARM_DISARM with the ACK shown.

Arming by command runs the same checks as the stick gesture; a refusal prints the firmware's
reason (its STATUSTEXT) and exits 1.
"""

from __future__ import annotations

import argparse

from pymavlink import mavutil

from megafc.link.connection import result_name
from megafc.tools.common import add_connect_args, open_link, print_json

_M = mavutil.mavlink


def run(args: argparse.Namespace) -> int:
    arm = args.command == "arm"
    conn = open_link(args)
    if conn is None:
        return 2
    try:
        ack, texts = conn.command_long(_M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0)
        word = "arm" if arm else "disarm"
        if ack is None:
            if args.json:
                print_json({"command": word, "result": None, "texts": texts})
            else:
                print(f"{word}: no COMMAND_ACK from the vehicle")
            return 1
        result = result_name(ack.result)
        # the ACK's result decides; the vehicle's texts around it are shown as the reason
        reason = texts if ack.result != _M.MAV_RESULT_ACCEPTED else []
        if args.json:
            print_json({"command": word, "result": result, "texts": texts})
        else:
            line = f"{word}: {result}"
            if reason:
                line += f" ({reason[0]})"
            print(line)
        return 0 if ack.result == _M.MAV_RESULT_ACCEPTED else 1
    finally:
        conn.close()


def register(sub: argparse._SubParsersAction) -> None:
    for name, what in (("arm", "arm the motors"), ("disarm", "disarm the motors")):
        p = sub.add_parser(name, help=f"{what} over COMMAND_LONG", description=__doc__)
        add_connect_args(p)
        p.add_argument("--json", action="store_true", help="machine-readable output")
        p.set_defaults(func=run)
