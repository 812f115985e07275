"""Shared fixtures: the native firmware build (cffi) and a fresh flight core per test."""

from __future__ import annotations

import pytest

from megafc._fc import ffi, lib
from megafc.sil.native import Firmware


@pytest.fixture()
def fw() -> Firmware:
    """A booted flight core with a level, still MPU9250 and an erased EEPROM."""
    f = Firmware(imu="mpu9250", erase_eeprom=True)
    f.boot(0)
    return f


@pytest.fixture()
def c() -> tuple:
    """(ffi, lib) for module-level tests that build their own structs."""
    return ffi, lib
