"""`megafc params --connect URL list|get NAME|set NAME VALUE|save FILE|load FILE|diff FILE`.

Every set is read back (the firmware answers each PARAM_SET with the value now in force, refused
or not) and retried on silence; a refusal (the board's PARAM_ERROR code) prints the firmware's
reason (its STATUSTEXT). The protocol client is megafc.link.params. `set`
and `load` then store the parameters in EEPROM (MAV_CMD_PREFLIGHT_STORAGE) unless --no-save.
Files hold one `NAME VALUE` per line (`#` comments; `NAME,VALUE` is read too), as MAVProxy's
`param save` writes them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from megafc import args as a
from megafc.link.params import (  # noqa: F401  (the names tools and tests import from here)
    Param,
    ParamClient,
    ParamError,
    f32,
    format_value,
    param_error_name,
    same_on_board,
)
from megafc.tools.common import add_connect_args, open_link, print_json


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
