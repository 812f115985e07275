"""`megafc signing setup|clear|check --connect URL`: MAVLink 2 signing keys on the board.

setup  sends SETUP_SIGNING with the key of --key FILE (32 raw bytes or a passphrase, as
       --signing-key). A board without a key takes it over the unsigned link; a board that has
       one takes a new key only when the request is signed with the current key (--signing-key).
       The new key is then tried: a signed command must be answered.
clear  sends SETUP_SIGNING with an all-zero key (what MAVProxy's `signing remove` sends), signed
       with --signing-key; the board then accepts unsigned commands again.
check  tells whether the board demands signatures: an unsigned SET_MESSAGE_INTERVAL (HEARTBEAT
       back to its default: changes nothing) is sent and, with --signing-key, a signed one.
Without the key the board can still be cleared by hand: see README, Security.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from megafc.link.connection import Connection, LinkError, load_signing_key
from megafc.tools.common import add_connect_args, open_link, print_json

EPOCH_2015 = 1420070400


def signing_timestamp() -> int:
    """10 us units since 2015-01-01 UTC (the MAVLink signing clock)."""
    return int((max(time.time(), EPOCH_2015) - EPOCH_2015) * 1e5)


def _texts_until(conn: Connection, wanted: tuple[str, ...], timeout: float) -> list[str]:
    texts: list[str] = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv(timeout=0.1)
        if m is not None and m.get_type() == "STATUSTEXT":
            texts.append(m.text)
            if any(w in m.text for w in wanted):
                break
    return texts


def _answers_command(conn: Connection) -> bool:
    """A state-changing command that changes nothing: the HEARTBEAT interval back to its
    default. Read-only requests would pass the board's gate unsigned and prove nothing."""
    ack, _ = conn.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HEARTBEAT, 0,
                               timeout=1.0, retries=1)
    return ack is not None


def _setup_signing(conn: Connection, key: bytes, timeout: float) -> list[str]:
    conn.send(conn.mav.setup_signing_encode(conn.target_system, conn.target_component, list(key),
                                            signing_timestamp()))
    return _texts_until(conn, ("Signing key", "Signing refused", "Signing: msg"), timeout)


def run(args: argparse.Namespace) -> int:
    try:
        new_key = load_signing_key(args.key) if args.action == "setup" else None
    except LinkError as e:
        print(f"megafc: {e}")
        return 2
    if args.action == "setup" and new_key == bytes(32):
        print("megafc: an all-zero key means 'no key'; use `megafc signing clear`")
        return 2
    conn = open_link(args)
    if conn is None:
        return 2
    out: dict[str, Any] = {"action": args.action}
    try:
        if args.action == "setup":
            assert new_key is not None
            texts = _setup_signing(conn, new_key, args.wait)
            conn.sign_with(new_key)
            ok = any("Signing key set" in t for t in texts) and _answers_command(conn)
        elif args.action == "clear":
            if conn.signing_key is None:
                print("megafc: clearing needs the current key (--signing-key FILE)")
                return 2
            texts = _setup_signing(conn, bytes(32), args.wait)
            ok = any("Signing key cleared" in t for t in texts)
        else:
            key = conn.signing_key
            conn.sign_with(None)
            unsigned_ok = _answers_command(conn)
            out["unsigned_commands_accepted"] = unsigned_ok
            if key is not None:
                conn.sign_with(key)
                out["signed_commands_accepted"] = _answers_command(conn)
            texts = []
            ok = True
        out["texts"] = texts
        out["ok"] = ok
        if args.json:
            print_json(out)
        else:
            for t in texts:
                print(f"vehicle: {t}")
            if args.action == "check":
                print("board demands signatures" if not out["unsigned_commands_accepted"]
                      else "board accepts unsigned commands (no key set)")
                if "signed_commands_accepted" in out:
                    print("signed with --signing-key: " +
                          ("accepted" if out["signed_commands_accepted"] else "NOT accepted"))
            else:
                print(f"signing {args.action}: {'done' if ok else 'FAILED'}")
        return 0 if ok else 1
    finally:
        conn.close()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("signing", help="set, clear or check the board's MAVLink signing key",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=["setup", "clear", "check"])
    add_connect_args(p)
    p.add_argument("--key", metavar="FILE",
                   help="setup: the new key (32 raw bytes or a passphrase)")
    p.add_argument("--wait", type=float, default=3.0, help="seconds to wait for the board's answer")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_checked)


def _checked(args: argparse.Namespace) -> int:
    if args.action == "setup" and not args.key:
        print("megafc: signing setup needs --key FILE")
        return 2
    return run(args)
