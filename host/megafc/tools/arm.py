"""`megafc arm` / `megafc disarm --connect URL`: MAV_CMD_COMPONENT_ARM_DISARM with the ACK shown.

Arming by command runs the same checks as the stick gesture. The COMMAND_ACK decides: its
result (MAV_RESULT, pymavlink's names) and, for a refusal, result_param2 = the firmware's
arm_result_t, named from the firmware extension's own constants (ARM_REFUSED_*). The
firmware's STATUSTEXT is shown as the reason in words; a refusal exits 1.
"""

from __future__ import annotations

import argparse

from pymavlink import mavutil

from megafc.link.connection import result_name
from megafc.tools.common import add_connect_args, open_link, print_json

_M = mavutil.mavlink


def refusal_name(code: int) -> str:
    """arm_result_t by the firmware's own name (ARM_REFUSED_* from the extension), else the
    number."""
    try:
        from megafc._fc import lib
    except ImportError:  # the extension is not built: the number alone
        return str(code)
    for name in dir(lib):
        if name.startswith("ARM_REFUSED_") and getattr(lib, name) == code:
            return name.removeprefix("ARM_REFUSED_").lower()
    return str(code)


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
        refused = ack.result != _M.MAV_RESULT_ACCEPTED
        code = int(getattr(ack, "result_param2", 0) or 0)
        why = refusal_name(code) if refused and code else None
        # the ACK decides; the vehicle's texts around it are the reason in words
        reason = texts if refused else []
        if args.json:
            print_json({"command": word, "result": result, "refusal": why,
                        "refusal_code": code if refused else None, "texts": texts})
        else:
            line = f"{word}: {result}" + (f" [{why}]" if why else "")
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
