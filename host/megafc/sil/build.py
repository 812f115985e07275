"""cffi build of the native firmware: the flight sources + hal/native as `megafc._fc`.

The source list is firmware/sources.mk's FC_SRCS, the one list the AVR image is built from too,
so the SIL always flies the same code as the board, plus hal/native (the host HAL) and sim/vbus.c
(the simulated I2C bus the HAL reads). Declarations come from preprocessing sil_api.h, next to
this file, never from a hand-kept copy.

Test builds of another parameter table (tests/param_variants.py): with MEGAFC_VARIANT=TAG and
MEGAFC_VARIANT_INC=DIR (holding config/param_list.h) the same sources become the module `_fc_TAG`
in build/variants/TAG/, DIR searched before firmware/src.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

from cffi import FFI

HOST = Path(__file__).resolve().parents[2]
ROOT = HOST.parent
SRC = ROOT / "firmware" / "src"
BUILD = ROOT / "build"
MAVLINK_OUT = BUILD / "mavlink"
HERE = Path(__file__).resolve().parent
STUBS = HERE / "cdef_stubs"
SIL_API = HERE / "sil_api.h"
VARIANT = os.environ.get("MEGAFC_VARIANT", "")
VARIANT_INC = os.environ.get("MEGAFC_VARIANT_INC", "")
EXTRA_INC = ["-I", VARIANT_INC] if VARIANT and VARIANT_INC else []
MODULE = f"_fc_{VARIANT}" if VARIANT else "megafc._fc"
OBJ_DIR = BUILD / "variants" / VARIANT / "obj" if VARIANT else BUILD / "native" / "obj"


def fc_sources() -> list[str]:
    """FC_SRCS from firmware/sources.mk (backslash-continued, whitespace separated)."""
    text = (ROOT / "firmware" / "sources.mk").read_text()
    m = re.search(r"^FC_SRCS\s*:?=\s*((?:.*\\\n)*.*)$", text, re.M)
    if not m:
        raise RuntimeError("FC_SRCS not found in firmware/sources.mk")
    return [s for s in m.group(1).replace("\\\n", " ").split() if s.endswith(".c")]


def make_var(name: str) -> list[str]:
    """A flag variable of sources.mk, expanded by make itself (so $(FC_WARN) nests work)."""
    out = subprocess.run(
        ["make", "-s", "-f", "-", "print"],
        input=f"include {ROOT}/firmware/sources.mk\nprint:\n\t@echo $({name})\n",
        capture_output=True, text=True, check=True,
    ).stdout
    return shlex.split(out)


def generate_mavlink() -> None:
    gen = SRC / "telemetry" / "gen_mavlink.py"
    if gen.exists():
        subprocess.run([sys.executable, str(gen), str(MAVLINK_OUT), "--quiet"], check=True)


def cdef_text() -> str:
    cc = os.environ.get("CC", "cc")
    out = subprocess.run(
        [cc, "-E", "-P", "-nostdinc", "-I", str(STUBS), *EXTRA_INC, "-I", str(SRC),
         str(SIL_API)],
        capture_output=True, text=True, check=True,
    ).stdout
    return out


def native_sources() -> list[Path]:
    return [*(SRC / s for s in fc_sources()), SRC / "hal" / "native" / "hal_native.c",
            SRC / "sim" / "vbus.c"]


def compile_objects() -> list[str]:
    """Our sources with the project's strict flags (warnings are errors); the cffi glue that
    links them is generated code and gets the compiler's defaults."""
    cc = os.environ.get("CC", "cc")
    flags = [*make_var("FC_CSTD"), *make_var("FC_WARN_NATIVE"), "-O2", "-fPIC",
             *EXTRA_INC, "-I", str(SRC), "-isystem", str(MAVLINK_OUT)]
    objs = []
    for src in native_sources():
        obj = OBJ_DIR / src.relative_to(SRC).with_suffix(".o")
        obj.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([cc, *flags, "-c", str(src), "-o", str(obj)], check=True)
        objs.append(str(obj))
    return objs


def make_builder() -> FFI:
    generate_mavlink()
    ffi = FFI()
    ffi.cdef(cdef_text())
    ffi.set_source(
        MODULE,
        '#include "sil_api.h"\n',
        include_dirs=[*([VARIANT_INC] if EXTRA_INC else []), str(SRC), str(HERE)],
        extra_compile_args=["-isystem", str(MAVLINK_OUT)],
        extra_objects=compile_objects(),
        libraries=["m"],
    )
    return ffi


ffibuilder = make_builder()

if __name__ == "__main__":
    # Direct build into the package folder (what `make native` runs), under the same file name
    # the editable install uses, so there is never a stale second copy that imports first.
    if VARIANT:
        out = BUILD / "variants" / VARIANT
        ffibuilder.compile(tmpdir=str(out / "cffi"), target=str(out / f"{MODULE}.abi3.so"),
                           verbose=False)
    else:
        ffibuilder.compile(tmpdir=str(BUILD / "cffi"),
                           target=str(HOST / "megafc" / "_fc.abi3.so"), verbose=False)
