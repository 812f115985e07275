"""Numbers in STATUSTEXTs (telemetry/mav_text.c's float formatter): its range tests read the
float's bits, so the edges where a soft-float comparison and a bit comparison could disagree
are pinned here (NaN, infinities, -0, 1e9, 1e5, 1000, denormals)."""

from __future__ import annotations

import struct

import pytest

from megafc._fc import ffi, lib


def fmt(bits: int) -> str:
    (v,) = struct.unpack("<f", struct.pack("<I", bits))
    t = ffi.new("mav_text_t *")
    lib.mav_text_add_float(t, v)
    return bytes(ffi.buffer(t.s, t.n)).decode()


@pytest.mark.parametrize("bits,text", [
    (0x00000000, "0"), (0x80000000, "0"),            # -0 prints without a sign
    (0x7FC00000, "nan"), (0xFFC00000, "nan"), (0x7FC00001, "nan"),
    (0x7F800000, "inf"), (0xFF800000, "-inf"),
    (0x4E6E6B28, "inf"), (0xCE6E6B28, "-inf"),       # 1e9 and beyond
    (0x4E6E6B27, "999999936"),                       # just below 1e9
    (0x47C35000, "100000"), (0x47C34F80, "99999"),   # 1e5: whole numbers from here
    (0x447A0000, "1000"), (0x4479FFFF, "1000"),      # 1000: one decimal from here
    (0xC47A0000, "-1000"), (0xBE99999A, "-0.3"), (0x3D9374BC, "0.072"),
    (0x3C858794, "0.0163"), (0x46FFFE00, "32767"),
    (0x80000001, "-0"), (0x00000001, "0"),           # denormals: a sign, then 0
])
def test_float_edges(bits: int, text: str) -> None:
    assert fmt(bits) == text
