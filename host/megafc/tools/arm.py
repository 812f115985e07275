"""`megafc arm` / `megafc disarm --connect URL`: MAV_CMD_COMPONENT_ARM_DISARM with the ACK shown.

Arming by command runs the same checks as the stick gesture; a refusal prints the firmware's
reason (its STATUSTEXT) and exits 1.
"""

from __future__ import annotations

import argparse

from megafc.link.connection import result_name
from megafc.tools.common import add_connect_args, open_link, print_json

MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_MODE_FLAG_SAFETY_ARMED = 128


def run(args: argparse.Namespace) -> int:
    arm = args.command == "arm"
    conn = open_link(args)
    if conn is None:
        return 2
    try:
        ack, texts = conn.command_long(MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0)
        word = "arm" if arm else "disarm"
        if ack is None:
            if args.json:
                print_json({"command": word, "result": None, "texts": texts})
            else:
                print(f"{word}: no COMMAND_ACK from the vehicle")
            return 1
        result = result_name(ack.result)
        reason = [t for t in texts if "refused" in t.lower()]
        if args.json:
            print_json({"command": word, "result": result, "texts": texts})
        else:
            line = f"{word}: {result}"
            if reason:
                line += f" ({reason[0]})"
            print(line)
        return 0 if ack.result == 0 else 1
    finally:
        conn.close()


def register(sub: argparse._SubParsersAction) -> None:
    for name, what in (("arm", "arm the motors"), ("disarm", "disarm the motors")):
        p = sub.add_parser(name, help=f"{what} over COMMAND_LONG", description=__doc__)
        add_connect_args(p)
        p.add_argument("--json", action="store_true", help="machine-readable output")
        p.set_defaults(func=run)
