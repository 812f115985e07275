"""STATUSTEXTs put together from shared parts (telemetry/mav_text.c), word for word: numbers
(the float formatter's range tests read the float's bits, so the edges where a soft-float
comparison and a bit comparison could disagree are pinned here: NaN, infinities, -0, 1e9, 1e5,
1000, denormals) and the texts that share a prefix kept once in flash."""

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


@pytest.mark.parametrize("code,text", [
    (lib.MAV_T_MODE_REFUSED, "Offboard mode refused: arm first"),
    (lib.MAV_T_MODE_OWNED, "Offboard mode refused: another client flies"),
    (lib.MAV_T_MODE_NOT_GCS, "Offboard mode refused: not MAV_GCS_SYSID"),
    (lib.MAV_T_MODE_FAILSAFE, "Offboard mode refused: RC failsafe"),
    (lib.MAV_T_MODE_OFFB, "Mode: offboard"),  # the other texts of the table: no prefix
    (lib.MAV_T_CAL_ARMED, "Calibration refused: armed"),
])
def test_offboard_mode_refusals_share_their_prefix(code: int, text: str) -> None:
    n = ffi.new("mav_note_t *", {"kind": lib.MAV_NOTE_TEXT, "code": code})
    t = ffi.new("mav_text_t *")
    lib.mav_note_text(n, ffi.new("char[17]"), t)
    assert bytes(ffi.buffer(t.s, t.n)).decode() == text
