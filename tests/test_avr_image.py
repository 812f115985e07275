"""The ATmega2560 image builds with warnings as errors and fits its budget (avr-size)."""

from __future__ import annotations

import struct

import pytest

from megafc.hil import harness

# firmware/avr.mk's budget (AVR_FLASH_MAX / AVR_SRAM_MAX): the goals of issue 9, 64 KB of
# flash and 3,072 B of static SRAM.
FLASH_MAX = 65536  # 64 KiB
SRAM_MAX = 3072

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")


@pytest.fixture(scope="module")
def size() -> dict[str, int]:
    harness.build()
    return harness.avr_size()


def test_flash_within_budget(size: dict[str, int]) -> None:
    assert 0 < size["flash"] <= FLASH_MAX, size


def test_static_sram_within_budget(size: dict[str, int]) -> None:
    assert 0 < size["sram"] <= SRAM_MAX, size


def test_hex_holds_only_flash_sections() -> None:
    """The simavr tag section (.mmcu at 0x910000) must not reach the bootloader."""
    harness.build()
    hexfile = harness.ELF.with_suffix(".hex")
    top = 0
    base = 0
    for line in hexfile.read_text().split():
        count, addr, kind = int(line[1:3], 16), int(line[3:7], 16), int(line[7:9], 16)
        if kind == 4:
            base = int(line[9:13], 16) << 16
        elif kind == 0:
            top = max(top, base + addr + count)
    assert 0 < top <= 256 * 1024 - 8 * 1024  # below the 8 KB bootloader of the Mega


# ---- the parameter table's decimal codes (config/param.c) ------------------------------------
def _f32(v: float) -> bytes:
    return struct.pack("<f", v)


def _next_f32(v: float, up: bool) -> float:
    """The float32 next to v: above it (up) or below it."""
    (bits,) = struct.unpack("<i", _f32(v))
    if v == 0.0:
        return struct.unpack("<f", struct.pack("<I", 1 if up else 0x80000001))[0]
    bits += 1 if (v > 0) == up else -1
    return struct.unpack("<f", struct.pack("<i", bits))[0]


@pytest.fixture(scope="module")
def board():
    harness.build()
    h = harness.Hil()
    h.run_us(1_500_000)  # boot; a blank EEPROM: every value at its default
    yield h
    h.close()


def _values(h: harness.Hil, n: int) -> list[bytes]:
    addr, size = h.sym("param_values")
    assert size == 4 * n
    raw = h.peek(addr, size)
    return [raw[4 * i: 4 * i + 4] for i in range(n)]


def test_defaults_decode_bit_for_bit(board):
    """Defaults and bounds sit in flash as 16-bit decimal codes; the AVR's soft-float decoding
    must give exactly the native build's floats (the literals of param_list.h)."""
    from megafc._fc import lib

    n = lib.PARAM_COUNT
    assert _values(board, n) == [_f32(lib.param_default(i)) for i in range(n)]


def test_bounds_decode_bit_for_bit(board):
    """Every row takes exactly its min and max and refuses the float just beyond either, over
    the AVR's MAVLink link: the bounds the image decodes are the native build's to the bit."""
    from pymavlink.dialects.v20 import common as mavlink2

    from megafc._fc import lib
    from megafc.sil.native import Firmware

    link = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    n = lib.PARAM_COUNT
    names = Firmware.param_names_static()

    def set_all(values: list[float]) -> None:
        # to every system: MAV_SYSID itself moves to its bounds
        for k in range(0, n, 6):
            for i in range(k, min(k + 6, n)):
                typ = (mavlink2.MAV_PARAM_TYPE_INT32 if lib.param_type(i) == lib.PARAM_T_INT
                       else mavlink2.MAV_PARAM_TYPE_REAL32)
                board.uart_rx(link.param_set_encode(0, 0, names[i].encode(), values[i],
                                                    typ).pack(link))
            board.run_us(100_000)
            board.uart_tx()  # answers and texts: not what this test reads

    for pick in (lib.param_max, lib.param_min):
        edge = [pick(i) for i in range(n)]
        set_all(edge)
        assert _values(board, n) == [_f32(v) for v in edge], pick.__name__
        beyond = [_next_f32(v, pick is lib.param_max) for v in edge]
        set_all(beyond)
        assert _values(board, n) == [_f32(v) for v in edge], pick.__name__
