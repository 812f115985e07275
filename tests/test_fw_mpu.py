"""MPU6050 / MPU9250 + AK8963 driver against the virtual register-file bus."""

from __future__ import annotations

import struct

import pytest

from megafc._fc import ffi, lib
from megafc.sil.native import Firmware


def init(imu="mpu9250", **kw):
    fw = Firmware(imu=imu, **kw)
    m = ffi.new("mpu_t *")
    return fw, m, lib.mpu_init(m)


@pytest.mark.parametrize(("imu", "kind", "whoami"), [("mpu6050", 1, 0x68), ("mpu9250", 2, 0x71)])
def test_detect_and_configure(imu, kind, whoami):
    fw, m, st = init(imu)
    assert st == lib.MPU_OK and m.kind == kind and m.whoami == whoami and m.healthy
    regs = fw.mpu.regs
    assert regs[0x1B] == 0x08  # gyro +-500 dps
    assert regs[0x1C] == 0x10  # accel +-8 g
    assert regs[0x1A] == 0x03  # DLPF
    assert regs[0x6B] == 0x01  # awake, PLL clock
    if imu == "mpu9250":
        assert regs[0x37] & 0x02  # bypass on: the AK8963 is reachable
        assert m.mag_present and fw.mag.regs[0x0A] == 0x16  # 16-bit continuous 100 Hz
    else:
        assert not m.mag_present


def test_asa_factors_read_from_fuse_rom():
    _, m, st = init("mpu9250", asa=(0xB0, 0x80, 0x40))
    assert st == lib.MPU_OK
    assert list(m.mag_asa) == pytest.approx([(0xB0 - 128) / 256 + 1, 1.0, (0x40 - 128) / 256 + 1])


def test_absent_device_reported_not_waited_on():
    fw, m, st = init("none")
    assert st == lib.MPU_ERR_ABSENT and m.kind == lib.MPU_KIND_NONE
    assert fw.hal.delay_us_total == 0  # gave up at the first NACK
    assert not lib.mpu_read(m)


def test_unknown_whoami():
    fw = Firmware(imu="mpu6050")
    fw.mpu.regs[0x75] = 0x12
    m = ffi.new("mpu_t *")
    assert lib.mpu_init(m) == lib.MPU_ERR_WHOAMI


def test_mag_missing_keeps_imu_usable():
    fw = Firmware(imu="mpu9250")
    fw.mag.present = False
    m = ffi.new("mpu_t *")
    assert lib.mpu_init(m) == lib.MPU_ERR_MAG
    assert m.kind == lib.MPU_KIND_9250 and m.healthy and not m.mag_present


def _reinit(fw, m):
    """A re-initialisation as the loop runs it: one stage per call, the waits returned."""
    lib.mpu_reinit_begin(m)
    waits, wait = [], ffi.new("uint32_t *")
    delayed = fw.hal.delay_us_total
    for _ in range(20):
        st = lib.mpu_setup_step(m, wait)
        if st != lib.MPU_IN_PROGRESS:
            break
        waits.append(wait[0])
    return st, waits, fw.hal.delay_us_total - delayed


def test_reinit_staged_never_busy_waits():
    """In the loop a re-initialisation must not hold a tick: the chip reset's 100 ms and the
    AK8963's 1 ms waits are returned to the caller, never spent in hal_delay_us."""
    fw, m, _ = init("mpu9250", asa=(0xB0, 0x80, 0x40))
    fw.mag.regs[0x0A] = 0x00  # powered down, as after a chip fault
    m.mag_asa = [1.0, 1.0, 1.0]
    st, waits, delayed = _reinit(fw, m)
    assert st == lib.MPU_OK and delayed == 0
    assert waits[0] == 100000 and waits.count(1000) == 4
    assert m.healthy and m.mag_present and fw.mag.regs[0x0A] == 0x16
    assert m.mag_asa[0] == pytest.approx((0xB0 - 128) / 256 + 1)
    fw.mag.present = False
    st, _, delayed = _reinit(fw, m)
    assert st == lib.MPU_ERR_MAG and delayed == 0 and m.healthy and not m.mag_present


def test_burst_read_big_endian_axes():
    fw, m, _ = init("mpu6050")
    fw.set_imu_bytes(struct.pack(">7h", 100, -200, 4096, -1234, 655, -6550, 32767))
    assert lib.mpu_read(m)
    assert list(m.accel) == [100, -200, 4096] and m.temp == -1234
    assert list(m.gyro) == [655, -6550, 32767]


def test_nack_mid_read_counted_and_values_kept():
    fw, m, _ = init("mpu6050")
    fw.set_imu_bytes(struct.pack(">7h", 1, 2, 3, 4, 5, 6, 7))
    assert lib.mpu_read(m)
    fw.set_imu_bytes(struct.pack(">7h", 9, 9, 9, 9, 9, 9, 9))
    fw.i2c_fault(0x68, "nack", after=5, count=1)
    errors = m.errors
    assert not lib.mpu_read(m)
    assert m.errors == errors + 1
    assert list(m.accel) == [1, 2, 3]  # a torn sample is not used
    assert lib.mpu_read(m) and list(m.accel) == [9, 9, 9]


def test_unhealthy_after_consecutive_failures_and_recovery():
    fw, m, _ = init("mpu6050")
    fw.i2c_fault(0x68, "timeout", count=lib.MPU_UNHEALTHY_AFTER)
    for _ in range(lib.MPU_UNHEALTHY_AFTER - 1):
        assert not lib.mpu_read(m)
    assert m.healthy
    assert not lib.mpu_read(m)
    assert not m.healthy
    assert lib.mpu_read(m) and m.healthy and m.consecutive_errors == 0


def test_mag_data_ready_overflow_and_little_endian():
    fw, m, _ = init("mpu9250")
    fw.mag.regs[0x02] = 0  # no new sample
    assert lib.mpu_read_mag(m) and not m.mag_fresh
    fw.set_mag_bytes(struct.pack("<3hB", 300, -400, 500, 0x10))
    assert lib.mpu_read_mag(m) and m.mag_fresh
    assert list(m.mag) == [300, -400, 500]
    assert fw.mag.regs[0x02] & 1 == 0  # reading ST2 released the sample
    fw.set_mag_bytes(struct.pack("<3hB", 1, 1, 1, 0x18))  # HOFL: magnetic overflow
    assert lib.mpu_read_mag(m) and not m.mag_fresh and m.mag_overflows == 1
    assert list(m.mag) == [300, -400, 500]
