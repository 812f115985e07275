"""IMU health: failure rate, frozen and implausible data, real dt, ground re-initialisation,
and what a fault does in flight (through cffi: the module alone, then the flight core)."""

from __future__ import annotations

import math
import random
import struct

import pytest
from test_fw_core import LEVEL, Bench

from megafc._fc import ffi, lib

TICK: int = lib.HAL_TICK_US
RATE, LOST = 0.25, 0.1


def noisy(rng: random.Random, gz: int = 0) -> bytes:
    """A resting MPU: a few counts of noise on every axis."""
    n = lambda: rng.randint(-4, 4)  # noqa: E731
    return struct.pack(">7h", n(), n(), 4096 + n(), 1000 + n(), n(), n(), gz + n())


class Health:
    def __init__(self) -> None:
        self.h = ffi.new("imuh_t *")
        self.t = 0
        lib.imuh_init(self.h, 0)
        self.rng = random.Random(1)

    def step(self, ok: bool = True, raw: bytes | None = None) -> bool:
        self.t += TICK
        data = raw if raw is not None else noisy(self.rng)
        return bool(lib.imuh_update(self.h, ok, data, self.t, lib.imuh_fail_limit(RATE),
                                    int(LOST * 1e6)))


def test_good_samples_ok_and_gap_is_one_tick():
    h = Health()
    for _ in range(50):
        assert h.step()
    assert h.h.level == lib.IMUH_OK and not h.h.fault
    assert h.h.gap_us == 4000


def test_failure_rate_not_only_consecutive_failures():
    """15 failed reads per good one never makes 25 in a row, yet the IMU is degraded."""
    h = Health()
    for _ in range(40):
        h.step()
    for i in range(16 * 6):
        good = (i % 16) == 15
        assert h.step(ok=good) == good
    assert h.h.level == lib.IMUH_DEGRADED and h.h.fault
    assert h.h.cause == lib.IMUH_CAUSE_BUS
    assert lib.imuh_fail_percent(h.h) >= 90
    assert h.h.gap_us == 16 * 4000  # the real time since the last usable one


def test_fail_limit_rounds_up():
    assert [lib.imuh_fail_limit(r) for r in (0.25, 0.2, 0.05, 1.0, 0.0)] == [8, 7, 2, 32, 1]


def test_below_rate_stays_ok():
    h = Health()
    for i in range(400):  # one failed read in 8: 12.5 % < 25 %
        h.step(ok=(i % 8) != 0)
    assert h.h.level == lib.IMUH_OK and not h.h.fault


def test_frozen_bytes_are_unusable_and_lost():
    h = Health()
    for _ in range(20):
        h.step()
    frozen = noisy(h.rng)
    assert h.step(raw=frozen)  # the first copy is a sample like any other
    results = [h.step(raw=frozen) for _ in range(30)]
    assert not any(results)
    assert h.h.level == lib.IMUH_LOST and h.h.cause == lib.IMUH_CAUSE_FROZEN
    assert h.h.frozen == 30


@pytest.mark.parametrize("raw", [bytes(14), b"\xff" * 14,
                                 struct.pack(">7h", 32767, -32768, 32767, 1200, -32768, 32767,
                                             32767)])
def test_implausible_data(raw):
    h = Health()
    for _ in range(20):
        h.step()
    assert not h.step(raw=raw)
    for _ in range(30):
        h.step(raw=raw)
    assert h.h.level == lib.IMUH_LOST and h.h.cause == lib.IMUH_CAUSE_IMPLAUSIBLE


def test_one_saturated_axis_is_plausible():
    h = Health()
    h.step()
    assert h.step(raw=struct.pack(">7h", 12, -40, 4100, 900, 32767, 3, -9))


def test_fault_latched_until_rearmed_and_good_data():
    h = Health()
    for _ in range(10):
        h.step()
    for _ in range(30):
        h.step(ok=False)
    assert h.h.fault and h.h.level == lib.IMUH_LOST
    for _ in range(400):  # good data again, but nobody re-initialised the chip
        h.step()
    assert h.h.fault and h.h.level == lib.IMUH_OK
    lib.imuh_rearm(h.h, h.t)
    for _ in range(lib.IMUH_CLEAR_GOOD - 1):
        h.step()
    assert h.h.fault
    h.step()
    assert not h.h.fault and h.h.cause == lib.IMUH_CAUSE_NONE


def test_rearmed_fault_stays_when_data_stays_bad():
    h = Health()
    for _ in range(30):
        h.step(ok=False)
    lib.imuh_rearm(h.h, h.t)
    for _ in range(300):
        h.step(ok=False)
    assert h.h.fault and not h.h.rearmed


# ---- the flight core --------------------------------------------------------------------
class Noisy(Bench):
    """A bench board whose MPU bytes carry noise like a real one (a tick writes a new sample)."""

    def __init__(self, gz: int = 0):
        super().__init__()
        self.rng = random.Random(2)
        self.gz = gz
        self.mpu_fault: str | None = None
        self.frozen: bytes | None = None

    def run(self, seconds, sticks=None, rc_on=True):
        if sticks is not None:
            self.rc.set(sticks)
        self.rc.enabled = rc_on
        for _ in range(round(seconds / 0.004)):
            self.t += 4000
            data = noisy(self.rng, self.gz)
            if self.mpu_fault == "frozen":
                self.frozen = self.frozen or data
                data = self.frozen
            elif self.mpu_fault == "zero":
                data = bytes(14)
            self.fw.set_imu_bytes(data)
            self.fw.rc_edges(self.rc.edges_until(self.t))
            self.fw.tick(self.t)


def flying() -> Noisy:
    b = Noisy()
    b.run(2.5)
    b.arm()
    b.run(0.5, (1500, 1500, 1500, 1500))
    assert b.fw.armed
    b.fw.events()
    return b


def test_attitude_integrates_real_time_across_failed_reads():
    """A constant 10 deg/s roll rate with 15 of 16 reads failing still gives 10 deg/s (within
    the 0.5 s before the ground re-initialisation starts)."""
    b = Noisy()
    b.run(2.5)
    assert not b.fw.state.calibrating
    b.gz = 0
    gx = 655  # 10 deg/s about the sensor x (= body roll)
    roll0 = b.fw.state.att.roll
    n = 0
    for _ in range(16 * 6):
        b.t += 4000
        b.fw.set_imu_bytes(struct.pack(">7h", 0, 0, 4096, n, gx, 0, 0))
        n += 1
        if n % 16:
            b.fw.i2c_fault(0x68, "nack", after=3, count=1)
        b.fw.rc_edges(b.rc.edges_until(b.t))
        b.fw.tick(b.t)
    # six usable samples, 64 ms apart: 0.384 s at 10 deg/s (a skipped-tick filter gets 0.024 s)
    got = math.degrees(b.fw.state.att.roll - roll0)
    assert got == pytest.approx(3.84, abs=0.1)
    assert b.fw.state.imuh.level == lib.IMUH_DEGRADED


def test_degraded_in_flight_keeps_flying_and_says_so():
    b = flying()
    dts = []
    for _ in range(16 * 20):
        if b.fw.state.ticks % 16:
            b.fw.i2c_fault(0x68, "nack", after=3, count=1)
        b.run(0.004)
        if b.fw.state.imu_fresh:
            dts.append(b.fw.state.ctrl_frames * 0.004)  # the controllers' period, frames
    assert b.fw.armed and b.fw.esc() != (1000, 1000, 1000, 1000)
    ev = b.fw.events()
    degraded = (lib.FC_IMU_REPORTED_DEGRADED << 4) | lib.IMUH_CAUSE_BUS
    assert ev.count((lib.FC_EVT_IMU_HEALTH, degraded)) == 1  # said once, not every flicker
    st = b.fw.state
    assert st.sensors_present & lib.FC_SENSOR_GYRO and not st.sensors_health & lib.FC_SENSOR_GYRO
    # the controllers ran at the sample period, once per usable sample
    assert len(dts) == 20 and dts[-5:] == pytest.approx([16 * 0.004] * 5)


def test_frozen_in_flight_blind_descent_then_motors_off():
    b = flying()
    thr = b.fw.state.sp.throttle
    b.mpu_fault = "frozen"
    b.run(0.2)
    st = b.fw.state
    assert b.fw.armed and st.imu_blind
    drop = b.fw.param("IMU_BLIND_DROP")
    assert st.imu_blind_thr == pytest.approx(thr - drop)
    esc = b.fw.esc()
    assert max(esc) - min(esc) < 60 and sum(esc) / 4 < thr  # level-ish, below the collective
    ev = b.fw.events()
    blind = (lib.FC_IMU_REPORTED_BLIND << 4) | lib.IMUH_CAUSE_FROZEN
    assert (lib.FC_EVT_IMU_HEALTH, blind) in ev
    b.run(b.fw.param("IMU_BLIND_TIME") - 0.3)
    assert b.fw.armed
    b.run(0.3)
    assert not b.fw.armed and b.fw.esc() == (1000, 1000, 1000, 1000)


def test_all_zero_data_in_flight_is_the_same_blind_descent():
    b = flying()
    b.mpu_fault = "zero"
    b.run(0.2)
    assert b.fw.state.imu_blind and b.fw.state.imuh.cause == lib.IMUH_CAUSE_IMPLAUSIBLE


def test_reinit_on_ground_then_cleared_by_good_data():
    b = Noisy()
    b.run(2.5)
    assert b.fw.state.led_state == lib.FC_LED_READY
    b.fw.i2c_fault(0x68, "timeout", count=40)
    b.run(0.3)
    st = b.fw.state
    assert st.imuh.fault and st.led_state == lib.FC_LED_FAULT
    recoveries = b.fw.hal.i2c_recoveries
    b.fw.mpu.regs[0x1B] = 0  # the chip lost its configuration (reset): re-init must rewrite it
    b.run(0.6)  # holdoff 0.5 s: bus recovery, WHO_AM_I, reset, configuration 100 ms later
    assert b.fw.hal.i2c_recoveries == recoveries + 1 and st.mpu.reinits == 1
    assert b.fw.mpu.regs[0x1B] == 0x08 and b.fw.mpu.regs[0x6B] == 0x01
    assert st.imuh.fault and st.imuh.rearmed  # configured, not yet proven by data
    assert st.calibrating  # a reset chip needs its gyro bias again
    b.run(1.1)
    assert not st.imuh.fault and (lib.FC_EVT_IMU_RECOVERED, 0) in b.fw.events()
    b.run(1.5)
    assert st.led_state == lib.FC_LED_READY
    b.arm()
    assert b.fw.armed


def test_faulted_imu_refuses_arming():
    b = Noisy()
    b.run(2.5)
    b.mpu_fault = "frozen"
    b.run(0.3)
    b.fw.events()
    b.arm()
    assert not b.fw.armed
    # the sensor fault, or (once the re-initialisation ran) the gyro calibration it restarts
    refusals = [arg for code, arg in b.fw.events() if code == lib.FC_EVT_ARM_REFUSED]
    assert refusals and set(refusals) <= {lib.ARM_REFUSED_SENSOR, lib.ARM_REFUSED_CALIBRATING}


def test_reinit_retried_while_the_data_stays_frozen():
    b = Noisy()
    b.run(2.5)
    b.mpu_fault = "frozen"
    b.run(5.5)
    assert b.fw.state.imuh.fault and b.fw.state.mpu.reinits >= 2


def test_constant_bytes_on_a_still_bench_are_frozen_without_temperature_noise():
    """What the bench dither in Firmware.tick() is for: a register file that never changes."""
    b = Bench(imu_bytes=LEVEL)
    b.fw.temp_noise = False
    b.run(0.5)
    assert b.fw.state.imuh.fault and b.fw.state.imuh.cause == lib.IMUH_CAUSE_FROZEN
