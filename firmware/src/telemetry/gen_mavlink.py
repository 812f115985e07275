#!/usr/bin/env python3
"""Generate the firmware's MAVLink 2 C headers: gen_mavlink.py OUTDIR [--force] [--quiet].

Runs pymavlink's mavgen (--lang=C --wire-protocol=2.0) on megafc.xml (next to this script), which
includes common.xml from the pymavlink wheel. The result lands in OUTDIR (the Makefile and the cffi
build use <repo>/build/mavlink) as OUTDIR/megafc/mavlink.h, OUTDIR/common/..., and so on; compile
with -isystem OUTDIR and include "megafc/mavlink.h".

Idempotent and fast when up to date: a stamp in OUTDIR holds a hash of every input (the dialect,
the wheel's XML, pymavlink's version and this script); when it matches nothing is regenerated.
Generation happens in a temporary sibling folder that replaces OUTDIR in one rename, under a lock,
so two builds running at once never see half-written headers.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import hashlib
import io
import os
import shutil
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_text  # next to this script

HERE = Path(__file__).resolve().parent
DIALECT = HERE / "megafc.xml"
STAMP = ".megafc-mavlink-stamp"


def wheel_xml_dir() -> Path:
    """The XML folder shipped inside the installed pymavlink wheel."""
    import pymavlink

    return Path(pymavlink.__file__).resolve().parent / "dialects" / "v20"


def input_hash(xml_dir: Path) -> str:
    """Content only (not paths): two venvs with the same pymavlink agree and do not fight."""
    h = hashlib.sha256()
    from importlib.metadata import PackageNotFoundError, version

    try:
        h.update(version("pymavlink").encode())
    except PackageNotFoundError:  # pragma: no cover - a source checkout without metadata
        h.update(b"unknown")
    for path in [Path(__file__).resolve(), DIALECT, *sorted(xml_dir.glob("*.xml"))]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def up_to_date(out: Path, digest: str) -> bool:
    stamp = out / STAMP
    return stamp.is_file() and stamp.read_text().strip() == digest and (
        out / "megafc" / "mavlink.h"
    ).is_file()


def generate(out: Path, xml_dir: Path, digest: str, quiet: bool) -> None:
    from pymavlink.generator import mavgen

    parent = out.parent
    work = Path(tempfile.mkdtemp(prefix=out.name + ".tmp-", dir=parent))
    try:
        xml_work = work / "_xml"
        xml_work.mkdir()
        for src in xml_dir.glob("*.xml"):
            shutil.copyfile(src, xml_work / src.name)
        shutil.copyfile(DIALECT, xml_work / DIALECT.name)
        gen = work / "gen"
        opts = mavgen.Opts(str(gen), wire_protocol="2.0", language="C", validate=False)
        chatter = io.StringIO()
        with contextlib.redirect_stdout(chatter if quiet else sys.stderr):
            ok = mavgen.mavgen(opts, [str(xml_work / DIALECT.name)])
        if ok is False or not (gen / "megafc" / "mavlink.h").is_file():
            sys.stderr.write(chatter.getvalue())
            raise RuntimeError("mavgen failed")
        (gen / STAMP).write_text(digest + "\n")
        old = None
        if out.exists():
            old = work / "old"
            os.replace(out, old)
        os.replace(gen, out)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--force", action="store_true", help="regenerate even when up to date")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    out: Path = args.outdir.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    xml_dir = wheel_xml_dir()
    if not (xml_dir / "common.xml").is_file():
        print(f"gen_mavlink: no common.xml in {xml_dir}", file=sys.stderr)
        return 1
    digest = input_hash(xml_dir)
    with open(out.parent / (out.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if args.force or not up_to_date(out, digest):
            if not args.quiet:
                print(f"gen_mavlink: generating MAVLink 2 C headers into {out}", file=sys.stderr)
            generate(out, xml_dir, digest, args.quiet)
        # The STATUSTEXT texts' encoded header goes next to them (every build that generates
        # these headers compiles the texts too); rewritten only when it changes.
        gen_text.write(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
