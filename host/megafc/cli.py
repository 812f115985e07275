"""megafc: one command, a subcommand per tool."""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from megafc import __version__
from megafc.args import Parser, UsageError, add_subcommands, check_required, one_line

# Each module adds its subcommands through register(subparsers); handlers return an exit code.
# User errors follow megafc.args: one line, exit status 2, found before any work starts.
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
    parser = Parser(prog="megafc", description=__doc__)
    parser.add_argument("--version", action="version", version=f"megafc {__version__}")
    sub = add_subcommands(parser, dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"megafc {args.command}"
    # A process started in the background by a non-interactive shell inherits SIGINT ignored, and
    # Python then installs no handler: Ctrl-C or a supervisor's SIGINT would not stop a tool that
    # drives the motors (esc-calibrate, motor-test) through its abort path. Always take it.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        check_required(args)
        return int(args.func(args))
    except UsageError as e:
        print(f"{prog}: {one_line(str(e))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`megafc params list | head`): stop quietly, like other tools.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
