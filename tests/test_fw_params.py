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
    lib.param_save()
    fw2 = Firmware()  # same EEPROM, like a power cycle
    fw2.boot(0)
    assert fw2.state.param_load == lib.PARAM_LOAD_OK
    assert fw2.param("RATE_RP_P") == pytest.approx(1.75) and fw2.param("FRAME") == 1


def saved_image():
    fw = Firmware(erase_eeprom=True)
    fw.boot(0)
    fw.set_param("RATE_RP_P", 1.75)
    lib.param_save()
    return fw


@pytest.mark.parametrize(("offset", "expect"), [
    (0, "PARAM_LOAD_BAD_MAGIC"), (2, "PARAM_LOAD_BAD_LAYOUT"), (4, "PARAM_LOAD_BAD_LAYOUT"),
    (10, "PARAM_LOAD_BAD_CRC"),
])
def test_corruption_falls_back_to_defaults(offset, expect):
    fw = saved_image()
    fw.eeprom[offset] = bytes([fw.eeprom[offset][0] ^ 0x5A])
    fw2 = Firmware()
    fw2.boot(0)
    assert fw2.state.param_load == getattr(lib, expect)
    assert fw2.param("RATE_RP_P") == pytest.approx(lib.param_default(idx("RATE_RP_P")))
    assert (lib.FC_EVT_PARAM_DEFAULTS, getattr(lib, expect)) in fw2.events()


def test_stored_value_out_of_range_rejected_whole():
    fw = saved_image()
    i = idx("RATE_RP_P")
    off = 6 + 4 * i
    fw.eeprom[off:off + 4] = struct.pack("<f", 1e6)
    # Re-seal the CRC so only the range check can catch it.
    n = lib.PARAM_COUNT
    body = bytes(fw.eeprom[0:6 + 4 * n])
    crc = lib.param_crc16(0xFFFF, body, len(body))
    fw.eeprom[6 + 4 * n:8 + 4 * n] = struct.pack("<H", crc)
    fw2 = Firmware()
    fw2.boot(0)
    assert fw2.state.param_load == lib.PARAM_LOAD_BAD_VALUE
    assert fw2.param("RATE_RP_P") == pytest.approx(lib.param_default(i))


def test_crc16_known_vector():
    # CRC-16/CCITT-FALSE of "123456789" is 0x29B1.
    assert lib.param_crc16(0xFFFF, b"123456789", 9) == 0x29B1
    assert ffi.sizeof("float") == 4
