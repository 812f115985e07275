"""megafc sil: fly a scenario against the native firmware build, or serve it over MAVLink."""

# The flight options and the flight itself (add_flight_args, fly) are shared with megafc hil.

from __future__ import annotations

import argparse

from megafc.scenario.cli import add_flight_args, add_serve_args, check_serve_options, fly


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sil", help="software-in-the-loop flight or MAVLink server",
                       description=__doc__)
    add_flight_args(p)
    add_serve_args(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    check_serve_options(args)
    if args.serve:
        from megafc.sil.serve import serve_main

        return serve_main(args)
    from megafc.sil.backend import SilBackend

    return fly(args, SilBackend())
