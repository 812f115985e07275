"""Shared bits of the MAVLink tools: the --connect / --signing-key options and opening the link."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from megafc.link.connection import Connection, LinkError, connect, load_signing_key


def add_connect_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--connect", "-c", required=True, metavar="URL",
                   help="/dev/ttyACM0[,115200] | tcp:HOST:PORT | udpin:HOST:PORT | "
                        "udpout:HOST:PORT (SIL: tcp:127.0.0.1:5760)")
    p.add_argument("--timeout", type=float, default=10.0,
                   help="seconds to wait for the vehicle's first HEARTBEAT (default 10)")
    p.add_argument("--signing-key", metavar="FILE", default=None,
                   help="sign what is sent (MAVLink 2 signing): FILE holds 32 raw key bytes or a "
                        "passphrase (SHA-256 of it is the key, as in MAVProxy)")


def signing_key(args: argparse.Namespace) -> bytes | None:
    path = getattr(args, "signing_key", None)
    return load_signing_key(path) if path else None


def open_link(args: argparse.Namespace, tlog: Any = None) -> Connection | None:
    try:
        return connect(args.connect, timeout=args.timeout, tlog=tlog,
                       signing_key=signing_key(args))
    except LinkError as e:
        print(f"megafc: {e}", file=sys.stderr)
        return None


def print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, sort_keys=False))
