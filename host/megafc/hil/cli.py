"""`megafc hil`: fly a scenario against the real AVR image running in simavr, or serve its
UART0 as a MAVLink link (`--serve tcp:HOST:PORT`), like `megafc sil --serve`."""

from __future__ import annotations

import argparse
from pathlib import Path

from megafc.args import UsageError
from megafc.scenario.cli import add_flight_args, add_serve_args, check_serve_options, fly


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("hil", help="fly a scenario on the AVR image in simavr, or serve it",
                       description=__doc__)
    add_flight_args(p)
    add_serve_args(p)
    p.add_argument("--flash-image", type=Path, metavar="flash.bin",
                   help="fly the code a bootloader programmed into an emulated board "
                        "(build/flash-emulated/flash.bin after make flash-emulated) instead of "
                        "the ELF's sections")
    p.add_argument("--twi-fast", action="store_true",
                   help="simavr's own TWI timing instead of real 400 kHz bus timing")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from megafc.hil.backend import HilBackend

    check_serve_options(args)
    if args.flash_image is not None and not args.flash_image.is_file():
        raise UsageError(f"no such flash image: {args.flash_image}")
    backend = HilBackend(twi_fast=args.twi_fast, flash_image=args.flash_image)
    try:
        if args.serve:
            from megafc.sil.serve import serve_main

            return serve_main(args, backend)
        return fly(args, backend)
    finally:
        backend.close()
