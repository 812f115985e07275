"""The signing clock's arithmetic (telemetry/mav_auth.c keeps timestamps as little-endian bytes,
not uint64_t): the board's clock holds SETUP_SIGNING's whole 64-bit initial timestamp, and a
frame's 48-bit timestamp is widened, never wrapped, against it."""

from __future__ import annotations

from megafc._fc import ffi, lib
from megafc.sil.native import Firmware


def _boot() -> Firmware:
    fw = Firmware(imu="mpu9250")
    fw.boot(0)
    return fw


def test_initial_timestamp_beyond_48_bits_is_kept_whole() -> None:
    _boot()
    key = ffi.new("uint8_t[32]", [7] * 32)
    assert lib.mav_auth_setup(key, 2**50 + 12345) == lib.MAV_AUTH_SETUP_SET
    assert lib.mav_auth_timestamp() == 2**50 + 12345


def test_initial_timestamp_only_moves_the_clock_forward() -> None:
    _boot()
    key = ffi.new("uint8_t[32]", [7] * 32)
    lib.mav_auth_setup(key, 5_000_000_000)
    lib.mav_auth_setup(key, 4_000_000_000)  # older: the clock keeps the newer value
    assert lib.mav_auth_timestamp() == 5_000_000_000
