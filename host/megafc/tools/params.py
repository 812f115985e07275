"""`megafc params --connect URL list|get NAME|set NAME VALUE|save FILE|load FILE|diff FILE`.

Every set is read back (the firmware answers each PARAM_SET with the value now in force, refused
or not) and retried on silence; a refusal prints the firmware's reason (its STATUSTEXT). `set`
and `load` then store the parameters in EEPROM (MAV_CMD_PREFLIGHT_STORAGE) unless --no-save.
Files hold one `NAME VALUE` per line (`#` comments; `NAME,VALUE` is read too), as MAVProxy's
`param save` writes them.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink import mavutil

from megafc import args as a
from megafc.link.connection import Connection, result_name
from megafc.tools.common import add_connect_args, open_link, print_json

_M = mavutil.mavlink
MAV_PARAM_TYPE_REAL32 = _M.MAV_PARAM_TYPE_REAL32


class ParamError(RuntimeError):
    pass


@dataclass
class Param:
    name: str
    value: float
    type: int
    index: int

    @property
    def is_int(self) -> bool:
        return self.type != MAV_PARAM_TYPE_REAL32

    def text(self) -> str:
        return format_value(self.value, self.is_int)


def f32(x: float) -> float:
    """The value as it travels: a 32-bit float."""
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def same_on_board(a_value: float, b_value: float) -> bool:
    """Equal as the board stores them: 32-bit floats within two units in the last place (a
    file written with 8 or 9 digits, 0.015000999 for 0.015001, lands on a neighbour)."""
    if math.isnan(a_value) or math.isnan(b_value):
        return math.isnan(a_value) and math.isnan(b_value)
    x, y = f32(a_value), f32(b_value)
    if x == y:
        return True
    ulp = float(np.spacing(np.float32(max(abs(x), abs(y)))))
    return abs(x - y) <= 2.0 * ulp


def format_value(v: float, is_int: bool = False) -> str:
    """The shortest text that reads back as the same 32-bit float."""
    if math.isfinite(v) and v == int(v) and (is_int or abs(v) < 1e7):
        return str(int(v))
    for digits in range(6, 10):
        text = f"{v:.{digits}g}"
        if f32(float(text)) == f32(v):
            return text
    return repr(v)


def _about(text: str, name: str) -> bool:
    """A firmware text naming this parameter: shown to the user as the reason of a refusal
    (whether a set was refused is decided by the value read back, never by the text)."""
    return text.startswith((name + "=", name + ":"))


class ParamClient:
    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.params: dict[str, Param] = {}
        self.count = 0
        self.texts: list[str] = []

    def _take(self, m: Any) -> Param | None:
        t = m.get_type()
        if t == "STATUSTEXT":
            self.texts.append(m.text)
            return None
        if t != "PARAM_VALUE" or m.get_srcSystem() != self.conn.target_system:
            return None
        p = Param(m.param_id, float(m.param_value), int(m.param_type), int(m.param_index))
        self.params[p.name] = p
        self.count = int(m.param_count)
        return p

    def fetch_all(self, timeout: float = 20.0, progress: bool = False) -> dict[str, Param]:
        c = self.conn
        by_index: dict[int, Param] = {}
        c.send(c.mav.param_request_list_encode(c.target_system, c.target_component))
        t0 = time.monotonic()
        end = t0 + timeout
        last_new = t0
        while time.monotonic() < end:
            m = c.recv(timeout=0.1)
            p = self._take(m) if m is not None else None
            if p is not None and p.index not in by_index:
                by_index[p.index] = p
                last_new = time.monotonic()
                if progress and sys.stderr.isatty():
                    print(f"\rparams {len(by_index)}/{self.count}", end="", file=sys.stderr)
            if self.count and len(by_index) >= self.count:
                break
            if time.monotonic() - last_new > 0.5:
                # the rest went missing: ask for each by index (a few at a time)
                missing = [i for i in range(self.count or 1) if i not in by_index]
                if not self.count:
                    c.send(c.mav.param_request_list_encode(c.target_system, c.target_component))
                for i in missing[:8]:
                    c.send(c.mav.param_request_read_encode(c.target_system, c.target_component,
                                                           b"", i))
                last_new = time.monotonic()
        if progress and sys.stderr.isatty():
            print(file=sys.stderr)
        if not self.count or len(by_index) < self.count:
            raise ParamError(f"parameter download incomplete: {len(by_index)}/{self.count}")
        self.elapsed = time.monotonic() - t0
        return {p.name: p for p in sorted(by_index.values(), key=lambda q: q.index)}

    # An answer either arrives within a few tens of ms or was lost on the link (a damaged frame
    # makes the parser discard up to a whole frame length after it): many short tries beat a
    # few long ones.
    RETRIES, WAIT = 8, 0.4

    def get(self, name: str, retries: int = RETRIES, wait: float = WAIT) -> Param:
        c = self.conn
        name = name.upper()
        for attempt in range(retries):
            self.texts.clear()
            c.send(c.mav.param_request_read_encode(c.target_system, c.target_component,
                                                   name.encode(), -1))
            end = time.monotonic() + wait
            while time.monotonic() < end:
                m = c.recv(timeout=0.1)
                p = self._take(m) if m is not None else None
                if p is not None and p.name == name:
                    return p
            if attempt == 1:
                self._check_exists(name)
        raise ParamError(f"{name}: no answer after {retries} tries")

    def _check_exists(self, name: str) -> None:
        """No answer to a name: the vehicle's own table (count and names, from the parameter
        protocol) tells an unknown name from a lossy link."""
        try:
            table = self.fetch_all(timeout=5.0)
        except ParamError:
            return  # the link is the problem: keep trying
        if name not in table:
            raise ParamError(f"{name}: no such parameter on the vehicle")

    def set(self, name: str, value: float, retries: int = RETRIES, wait: float = WAIT) -> Param:
        """Sets and reads back; raises ParamError with the firmware's reason when refused."""
        c = self.conn
        name = name.upper()
        known = self.params.get(name)
        if known is None:
            # The board refuses a set that names another type than the parameter's own: learn
            # it first (one read; an unknown name raises here, found in the vehicle's table).
            known = self.get(name, retries=retries, wait=wait)
        ptype = known.type
        for _ in range(retries):
            self.texts.clear()
            c.send(c.mav.param_set_encode(c.target_system, c.target_component, name.encode(),
                                          float(value), ptype))
            end = time.monotonic() + wait
            got: Param | None = None
            while time.monotonic() < end:
                m = c.recv(timeout=0.1)
                p = self._take(m) if m is not None else None
                if p is not None and p.name == name:
                    got = p
                    end = min(end, time.monotonic() + 0.2)  # a refusal text follows closely
            if got is None:
                continue
            if same_on_board(got.value, value):
                return got
            reason = [t for t in self.texts if _about(t, name)]
            why = reason[0] if reason else f"{name} refused: the vehicle kept {got.text()}"
            raise ParamError(why)
        raise ParamError(f"{name}: no answer after {retries} tries")

    def save_eeprom(self) -> tuple[bool, str]:
        ack, texts = self.conn.command_long(_M.MAV_CMD_PREFLIGHT_STORAGE, 1)
        if ack is not None and ack.result == _M.MAV_RESULT_TEMPORARILY_REJECTED:
            # The board writes its EEPROM at most once per 2 s (endurance): wait and ask again.
            time.sleep(2.2)
            ack, texts = self.conn.command_long(_M.MAV_CMD_PREFLIGHT_STORAGE, 1)
        if ack is None:
            return False, "no COMMAND_ACK for the EEPROM save"
        ok = ack.result == _M.MAV_RESULT_ACCEPTED
        note = "; ".join(texts) if texts else result_name(ack.result)
        return ok, note


def read_file(path: Path) -> dict[str, float]:
    out: dict[str, float] = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.replace(",", " ").split()
        if len(parts) < 2:
            raise ParamError(f"{path}:{n}: expected NAME VALUE")
        try:
            name = a.param_name(parts[0])
            out[name] = a.float32(parts[1])
        except argparse.ArgumentTypeError as e:
            raise ParamError(f"{path}:{n}: {e}") from None
    return out


def write_file(path: Path, params: dict[str, Param]) -> None:
    lines = [f"{p.name:<16} {p.text()}" for p in params.values()]
    path.write_text("# megafc parameters\n" + "\n".join(lines) + "\n")


def _diff(vehicle: dict[str, Param], file: dict[str, float]) -> list[dict[str, Any]]:
    rows = []
    for name, v in file.items():
        p = vehicle.get(name)
        if p is None:
            rows.append({"name": name, "file": v, "vehicle": None})
        elif not same_on_board(v, p.value):
            rows.append({"name": name, "file": v, "vehicle": p.value})
    for name, p in vehicle.items():
        if name not in file:
            rows.append({"name": name, "file": None, "vehicle": p.value})
    return rows


def run(args: argparse.Namespace) -> int:
    if args.op in ("load", "diff"):
        try:
            args.wanted = read_file(args.file)  # a bad file is a user error: before the link
        except ParamError as e:
            raise a.UsageError(str(e)) from None
    conn = open_link(args)
    if conn is None:
        return 2
    try:
        return _run(args, ParamClient(conn))
    except ParamError as e:
        print(f"megafc params: {e}", file=sys.stderr)
        return 1
    finally:
        conn.close()


def _persist(args: argparse.Namespace, pc: ParamClient) -> int:
    if args.no_save:
        return 0
    ok, note = pc.save_eeprom()
    if not args.json:
        print(f"EEPROM: {note}" if ok else f"EEPROM save failed: {note}")
    return 0 if ok else 1


def _run(args: argparse.Namespace, pc: ParamClient) -> int:
    op = args.op
    if op == "list":
        params = pc.fetch_all(progress=not args.json)
        if args.json:
            print_json({"count": len(params), "seconds": round(pc.elapsed, 3),
                        "params": {n: p.value for n, p in params.items()}})
        else:
            for p in params.values():
                print(f"{p.name:<16} {p.text()}")
            print(f"{len(params)} parameters in {pc.elapsed:.2f} s", file=sys.stderr)
        return 0
    if op == "get":
        p = pc.get(args.name)
        print_json({p.name: p.value}) if args.json else print(f"{p.name:<16} {p.text()}")
        return 0
    if op == "set":
        p = pc.set(args.name, args.value)
        if args.json:
            print_json({"name": p.name, "value": p.value, "saved": not args.no_save})
        else:
            print(f"{p.name:<16} {p.text()} (read back)")
        return _persist(args, pc)
    if op == "save":
        params = pc.fetch_all(progress=not args.json)
        write_file(args.file, params)
        if args.json:
            print_json({"file": str(args.file), "count": len(params)})
        else:
            print(f"{len(params)} parameters written to {args.file}")
        return 0
    wanted = args.wanted
    params = pc.fetch_all(progress=not args.json)
    rows = _diff(params, wanted)
    if op == "diff":
        if args.json:
            print_json({"differences": rows})
        else:
            for r in rows:
                fv = "-" if r["file"] is None else format_value(r["file"])
                vv = "-" if r["vehicle"] is None else format_value(r["vehicle"])
                print(f"{r['name']:<16} file {fv:>12}   vehicle {vv:>12}")
            print(f"{len(rows)} difference(s)", file=sys.stderr)
        return 0 if not rows else 3
    # load: set what differs, each read back; unknown names are reported, not fatal
    failures: list[str] = []
    changed = 0
    for r in rows:
        if r["file"] is None:
            continue
        if r["vehicle"] is None:
            failures.append(f"{r['name']}: no such parameter on the vehicle")
            continue
        try:
            pc.set(r["name"], r["file"])
            changed += 1
        except ParamError as e:
            failures.append(str(e))
    if args.json:
        print_json({"changed": changed, "failures": failures})
    else:
        print(f"{changed} parameter(s) changed from {args.file}")
        for f in failures:
            print(f"refused: {f}")
    rc = _persist(args, pc) if changed else 0
    return 1 if failures else rc


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("params", help="list, get, set, save, load or diff vehicle parameters",
                       description=__doc__)
    add_connect_args(p)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    ops = a.add_subcommands(p, dest="op", required=True, metavar="OP")
    children = [ops.add_parser("list", help="download and print every parameter")]
    g = ops.add_parser("get", help="read one parameter")
    g.add_argument("name", type=a.param_name)
    s = ops.add_parser("set", help="set one parameter (read back, then saved to EEPROM)")
    s.add_argument("name", type=a.param_name)
    s.add_argument("value", type=a.float32, help="a number (negative ones need no --)")
    s.add_argument("--no-save", action="store_true", help="do not store in EEPROM")
    sv = ops.add_parser("save", help="write every parameter to FILE")
    sv.add_argument("file", type=a.output_file)
    ld = ops.add_parser("load", help="set the parameters of FILE that differ, then save")
    ld.add_argument("file", type=a.text_file)
    ld.add_argument("--no-save", action="store_true", help="do not store in EEPROM")
    df = ops.add_parser("diff", help="compare FILE with the vehicle (exit 3 if they differ)")
    df.add_argument("file", type=a.text_file)
    children += [g, s, sv, ld, df]
    a.repeat_options(p, children)
    p.set_defaults(func=run)
