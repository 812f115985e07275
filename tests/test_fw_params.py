"""Parameter table: validation, names, EEPROM image and its fallbacks."""

from __future__ import annotations

import math
import struct

import pytest

from megafc._fc import ffi, lib
from megafc.sil.native import Firmware, ParamError


def idx(name):
    i = lib.param_find(name.encode())
    assert i >= 0, name
    return i


def test_names_unique_and_short(fw):
    names = fw.param_names()
    assert len(names) == lib.PARAM_COUNT == len(set(names))
    assert all(0 < len(n) <= 16 for n in names)
    assert lib.param_find(b"NO_SUCH_PARAM") == -1


def test_defaults_inside_their_ranges():
    for i in range(lib.PARAM_COUNT):
        d, lo, hi = lib.param_default(i), lib.param_min(i), lib.param_max(i)
        assert lo <= d <= hi
        assert lib.param_check(i, d) == lib.PARAM_OK


@pytest.mark.parametrize(("value", "err"), [
    (math.nan, "PARAM_ERR_NOT_FINITE"), (math.inf, "PARAM_ERR_NOT_FINITE"),
    (-math.inf, "PARAM_ERR_NOT_FINITE"), (1e9, "PARAM_ERR_RANGE"), (-1.0, "PARAM_ERR_RANGE"),
])
def test_bad_values_change_nothing(fw, value, err):
    i = idx("RATE_RP_P")
    before = lib.param_values[i]
    assert lib.param_set(i, value) == getattr(lib, err)
    assert lib.param_values[i] == before


def test_integer_parameter_refuses_fraction(fw):
    assert lib.param_set(idx("ESC_IDLE"), 1100.5) == lib.PARAM_ERR_NOT_INT
    with pytest.raises(ParamError, match="not an integer"):
        fw.set_param("ESC_IDLE", 1100.5)


def test_integer_check_on_every_int_parameter(fw):
    # param_check tests whole numbers by a round trip through int32_t, exact within +-2^24:
    # every int parameter's range must lie there, and the check must hold over its whole range
    ints = [i for i in range(lib.PARAM_COUNT) if lib.param_type(i) == lib.PARAM_T_INT]
    assert ints
    for i in ints:
        lo, hi = lib.param_min(i), lib.param_max(i)
        assert -(2.0 ** 24) < lo <= hi < 2.0 ** 24
        assert lib.param_check(i, lo) == lib.param_check(i, hi) == lib.PARAM_OK
        if hi - lo >= 1.0:
            for frac in (lo + 0.5, hi - 0.5, math.nextafter(hi, -math.inf),
                         math.nextafter(lo, math.inf)):
                f32 = struct.unpack("<f", struct.pack("<f", frac))[0]
                if f32 != math.floor(f32):
                    assert lib.param_check(i, frac) == lib.PARAM_ERR_NOT_INT, (i, frac)
        if lo <= 0.0 <= hi:
            assert lib.param_check(i, -0.0) == lib.PARAM_OK


def test_unknown_index(fw):
    assert lib.param_set(lib.PARAM_COUNT, 1.0) == lib.PARAM_ERR_UNKNOWN


def test_armed_lock_only_for_flagged(fw):
    lib.param_set_armed_lock(True)
    try:
        assert lib.param_set(idx("FRAME"), 1.0) == lib.PARAM_ERR_ARMED
        assert lib.param_set(idx("RATE_RP_P"), 1.5) == lib.PARAM_OK
    finally:
        lib.param_set_armed_lock(False)
    assert lib.param_set(idx("FRAME"), 1.0) == lib.PARAM_OK


def test_eeprom_round_trip_survives_reboot():
    fw = Firmware(erase_eeprom=True)
    fw.boot(0)
    assert fw.state.param_load == lib.PARAM_LOAD_BAD_MAGIC  # virgin EEPROM: defaults
    fw.set_param("RATE_RP_P", 1.75)
    fw.set_param("FRAME", 1)
    assert lib.param_save(0) == lib.PARAM_SAVE_OK
    fw2 = Firmware()  # same EEPROM, like a power cycle
    fw2.boot(0)
    assert fw2.state.param_load == lib.PARAM_LOAD_OK
    assert fw2.param("RATE_RP_P") == pytest.approx(1.75) and fw2.param("FRAME") == 1


def saved_image(saves: int = 1) -> Firmware:
    fw = Firmware(erase_eeprom=True)
    fw.boot(0)
    for k in range(saves):
        fw.set_param("RATE_RP_P", 1.75 + k)
        assert lib.param_save(k * 3_000_000) == lib.PARAM_SAVE_OK
    return fw


HDR, REC = 8, 8
COPY_B = 1024


def copy_bytes(fw: Firmware, base: int) -> bytes:
    return bytes(fw.eeprom[base:base + HDR + REC * lib.PARAM_COUNT + 2])


def test_identical_save_writes_nothing_and_saves_are_rate_limited():
    fw = saved_image()
    writes = fw.hal.eeprom_writes
    assert lib.param_save(10_000_000) == lib.PARAM_SAVE_UNCHANGED
    assert fw.hal.eeprom_writes == writes
    fw.set_param("RATE_RP_P", 2.0)
    assert lib.param_save(10_500_000) == lib.PARAM_SAVE_OK
    fw.set_param("RATE_RP_P", 2.5)
    assert lib.param_save(11_000_000) == lib.PARAM_SAVE_TOO_SOON  # 0.5 s after the last write
    assert lib.param_save(12_600_000) == lib.PARAM_SAVE_OK


def test_saves_alternate_between_the_two_copies():
    fw = saved_image(saves=2)
    a, b = copy_bytes(fw, 0), copy_bytes(fw, COPY_B)
    seq_a, seq_b = struct.unpack_from("<H", a, 4)[0], struct.unpack_from("<H", b, 4)[0]
    assert {seq_a, seq_b} == {1, 2}


@pytest.mark.parametrize("cut", [0, 1, 9, 100, -3, -1])
def test_torn_save_loses_nothing(cut):
    """Power lost during a save: the copy being written is invalid (its magic goes last), the
    other still holds the previous save, complete."""
    fw = saved_image(saves=1)  # RATE_RP_P 1.75 in copy A (seq 1)
    older = copy_bytes(fw, 0)
    fw.set_param("RATE_RP_P", 3.5)
    fw.set_param("ANGLE_MAX", 44.0)
    assert lib.param_save(5_000_000) == lib.PARAM_SAVE_OK  # into copy B (seq 2)
    full = copy_bytes(fw, COPY_B)
    # Replay the write order of param_save up to `cut` bytes: magic cleared first, then the
    # rest in order, the magic last.
    order = [0, 1, *range(2, len(full)), 0, 1]
    n = cut if cut >= 0 else len(order) + cut
    blank = bytearray(b"\xff" * len(full))
    blank[0:2] = b"\xff\xff"
    for k in range(n):
        i = order[k]
        blank[i] = full[i] if k >= 2 else 0xFF
    fw.eeprom[COPY_B:COPY_B + len(full)] = bytes(blank)
    assert copy_bytes(fw, 0) == older
    fw2 = Firmware()
    fw2.boot(0)
    assert fw2.state.param_load == lib.PARAM_LOAD_OK
    assert fw2.param("RATE_RP_P") == pytest.approx(1.75)  # the previous save, whole
    assert fw2.param("ANGLE_MAX") == pytest.approx(lib.param_default(idx("ANGLE_MAX")))


@pytest.mark.parametrize(("offset", "expect"), [(0, "PARAM_LOAD_BAD_MAGIC"),
                                                (10, "PARAM_LOAD_BAD_CRC")])
def test_corruption_falls_back_to_defaults(offset, expect):
    fw = saved_image()
    fw.eeprom[offset] = bytes([fw.eeprom[offset][0] ^ 0x5A])
    fw2 = Firmware()
    fw2.boot(0)
    assert fw2.state.param_load == getattr(lib, expect)
    assert fw2.param("RATE_RP_P") == pytest.approx(lib.param_default(idx("RATE_RP_P")))
    assert (lib.FC_EVT_PARAM_DEFAULTS, getattr(lib, expect)) in fw2.events()


def test_old_layout_image_reported():
    fw = Firmware(erase_eeprom=True)
    fw.eeprom[0:2] = struct.pack("<H", lib.PARAM_V1_MAGIC)
    fw.boot(0)
    assert fw.state.param_load == lib.PARAM_LOAD_BAD_LAYOUT


def reseal(fw: Firmware, base: int = 0) -> None:
    n = struct.unpack_from("<B", bytes(fw.eeprom[base + 3:base + 4]))[0]
    body = bytes(fw.eeprom[base:base + HDR + REC * n])
    crc = lib.param_crc16(0xFFFF, body, len(body))
    fw.eeprom[base + HDR + REC * n:base + HDR + REC * n + 2] = struct.pack("<H", crc)


def test_stored_value_out_of_range_defaults_only_that_row():
    fw = saved_image()
    fw.set_param("ANGLE_MAX", 44.0)
    lib.param_save(9_000_000)  # copy B now newest
    i = idx("RATE_RP_P")
    off = COPY_B + HDR + REC * i + 4
    fw.eeprom[off:off + 4] = struct.pack("<f", 1e6)
    reseal(fw, COPY_B)  # so only the range check can catch it
    fw2 = Firmware()
    fw2.boot(0)
    assert fw2.state.param_load == lib.PARAM_LOAD_PARTIAL
    assert lib.param_load_defaulted() == 1
    assert fw2.param("RATE_RP_P") == pytest.approx(lib.param_default(i))
    assert fw2.param("ANGLE_MAX") == pytest.approx(44.0)
    assert (lib.FC_EVT_PARAM_PARTIAL, 1) in fw2.events()


def test_crc16_known_vector():
    # CRC-16/CCITT-FALSE of "123456789" is 0x29B1.
    assert lib.param_crc16(0xFFFF, b"123456789", 9) == 0x29B1
    assert ffi.sizeof("float") == 4


def test_verified_save_reads_back_without_touching_the_values():
    fw = Firmware(erase_eeprom=True)
    fw.boot(0)
    fw.set_param("RATE_RP_P", 1.25)
    gen = lib.param_generation()
    assert lib.param_save_verified(0) == lib.PARAM_SAVE_OK
    assert lib.param_save_verified(100_000) == lib.PARAM_SAVE_UNCHANGED
    assert lib.param_generation() == gen  # nothing was loaded over the values in force
    assert fw.param("RATE_RP_P") == pytest.approx(1.25)
    fw.set_param("RATE_RP_P", 1.5)
    assert lib.param_save_verified(500_000) == lib.PARAM_SAVE_TOO_SOON
    assert lib.param_save_verified(2_500_000) == lib.PARAM_SAVE_OK
