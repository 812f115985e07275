"""`megafc`: one command, a subcommand per tool."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# Each module adds its subcommands through register(subparsers); handlers return an exit code.
COMMAND_MODULES = (
    "megafc.sil.cli",
    "megafc.hil.cli",
    "megafc.hil.flash",
    "megafc.scenario.fault_cli",
    "megafc.bench",
    "megafc.tools.telemetry",
    "megafc.tools.params",
    "megafc.tools.arm",
    "megafc.tools.signing",
    "megafc.tools.plot",
    "megafc.tools.magcal",
    "megafc.lab.cli",
    # setup of a new build: receiver, ESCs, accelerometer, motor test, reboot
    "megafc.tools.radio",
    "megafc.tools.esc_calibrate",
    "megafc.tools.calibrate",
    "megafc.tools.motor_test",
    "megafc.tools.reboot",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="megafc", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`megafc params list | head`): stop quietly, like other tools.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
