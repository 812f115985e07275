"""The flight core as a whole: calibration, arming through the sticks, failsafe, LED, safety."""

from __future__ import annotations

import math
import random
import struct

import pytest

from megafc._fc import lib
from megafc.sil.native import Firmware
from megafc.sil.rc import RcEncoder

LEVEL = struct.pack(">7h", 0, 0, 4096, 0, 0, 0, 0)


class Bench:
    """A firmware on the bench: level and still, receiver on, time moved by hand."""

    def __init__(self, imu="mpu9250", imu_bytes=LEVEL):
        self.fw = Firmware(imu=imu, erase_eeprom=True)
        self.fw.set_imu_bytes(imu_bytes)
        self.fw.boot(0)
        self.rc = RcEncoder()
        self.t = 0

    def run(self, seconds, sticks=None, rc_on=True):
        if sticks is not None:
            self.rc.set(sticks)
        self.rc.enabled = rc_on
        for _ in range(round(seconds / 0.004)):
            self.t += 4000
            self.fw.rc_edges(self.rc.edges_until(self.t))
            self.fw.tick(self.t)

    def arm(self):
        """The chapter-4 gesture, held past ARM_HOLD."""
        self.run(1.2, (1500, 1500, 1000, 1000))
        self.run(0.3, (1500, 1500, 1000, 1500))


def test_boot_calibrates_then_ready():
    b = Bench()
    assert b.fw.state.calibrating
    b.run(1.0)
    assert b.fw.state.calibrating and b.fw.state.led_state == lib.FC_LED_CALIBRATING
    assert b.fw.esc() == (1000, 1000, 1000, 1000)
    b.run(1.2)
    assert not b.fw.state.calibrating and b.fw.state.led_state == lib.FC_LED_READY
    assert (lib.FC_EVT_GYRO_CAL_DONE, 0) in b.fw.events()


def test_gyro_bias_estimated():
    b = Bench(imu_bytes=struct.pack(">7h", 0, 0, 4096, 0, 131, -65, 33))
    b.run(2.5)
    bias = [math.degrees(x / 2**20) for x in b.fw.state.gyro_bias_q]  # rad/s Q20
    # Sensor FLU -> body FRD: y and z flip sign.
    assert bias == pytest.approx([131 / 65.5, 65 / 65.5, -33 / 65.5], abs=1e-3)
    assert all(abs(g / 2**20) < 1e-6 for g in b.fw.state.gyro_q)


def test_gyro_calibration_restarts_when_board_moves():
    b = Bench()
    b.run(1.0)
    b.fw.set_imu_bytes(struct.pack(">7h", 0, 0, 4096, 0, 655, 0, 0))  # 10 deg/s: moved
    b.run(0.1)
    b.fw.set_imu_bytes(LEVEL)
    b.run(1.5)
    assert b.fw.state.calibrating  # restarted 1.1 s ago: not done yet
    assert (lib.FC_EVT_GYRO_CAL_RESTART, 0) in b.fw.events()
    b.run(0.7)
    assert not b.fw.state.calibrating


def test_level_calibration_trims_accelerometer():
    tilted = struct.pack(">7h", 82, -41, 4095, 0, 0, 0, 0)  # ~1.1 deg, ~0.6 deg mounting error
    b = Bench(imu_bytes=tilted)
    assert lib.fc_level_calibrate(0)
    b.run(2.5)
    assert b.fw.param("ACC_TRIM_X") == pytest.approx(82 / 4096, abs=1e-4)
    assert b.fw.param("ACC_TRIM_Y") == pytest.approx(41 / 4096, abs=1e-4)
    assert abs(b.fw.state.att.roll) < 1e-3 and abs(b.fw.state.att.pitch) < 1e-3


def test_stick_gesture_arms_and_disarms():
    b = Bench()
    b.run(2.5)
    b.arm()
    assert b.fw.armed and b.fw.esc() == (1100, 1100, 1100, 1100)  # idle
    assert b.fw.state.led_state == lib.FC_LED_ARMED
    b.run(0.8, (1500, 1500, 1000, 2000))
    assert b.fw.armed  # held shorter than ARM_HOLD
    b.run(0.4, (1500, 1500, 1000, 2000))
    assert not b.fw.armed and b.fw.esc() == (1000, 1000, 1000, 1000)


def test_no_arming_while_calibrating_or_without_imu():
    b = Bench()
    b.arm()  # still calibrating
    assert not b.fw.armed
    assert (lib.FC_EVT_ARM_REFUSED, lib.ARM_REFUSED_CALIBRATING) in b.fw.events()
    n = Bench(imu="none")
    assert n.fw.state.imu_status == lib.MPU_ERR_ABSENT
    n.run(3.0)
    n.arm()
    assert not n.fw.armed and n.fw.state.led_state == lib.FC_LED_FAULT
    assert n.fw.esc() == (1000, 1000, 1000, 1000)


def test_garbage_never_spins_disarmed_motors():
    """Random edges, sensor bytes, battery and serial bytes: disarmed means 1000 us."""
    rng = random.Random(11)
    b = Bench()
    for k in range(5000):
        b.t += 4000
        for _ in range(rng.randrange(0, 6)):
            b.fw.rc_edges([(rng.randrange(0, 32), rng.randrange(0, 65536))])
        if rng.random() < 0.3:
            b.fw.set_imu_bytes(bytes(rng.randrange(256) for _ in range(14)))
        b.fw.set_adc(rng.randrange(0, 1024))
        b.fw.uart_rx(bytes(rng.randrange(256) for _ in range(rng.randrange(0, 20))))
        b.fw.tick(b.t)
        b.fw.uart_tx()
        if b.fw.state.arm.state != lib.ARM_ARMED:
            assert b.fw.esc() == (1000, 1000, 1000, 1000), k


def test_receiver_loss_levels_lands_on_the_probe_then_disarms():
    """On the bench the board sits still: the landing's ground probe gets no answer, the land
    detector confirms, the motors idle and stop."""
    b = Bench()
    b.run(2.5)
    b.arm()
    b.run(1.0, (1500, 1500, 1500, 1500))
    assert b.fw.armed and not b.fw.state.land.landed
    b.run(0.5, rc_on=False)
    assert b.fw.state.fs.phase == lib.FS_GUARD
    assert b.fw.state.sp.throttle == 1500  # guard holds the last throttle, level
    b.run(0.8, rc_on=False)
    assert b.fw.state.fs.phase == lib.FS_LANDING
    assert b.fw.state.sp.roll == 0 and b.fw.state.sp.pitch == 0
    assert abs(b.fw.state.sp.throttle - b.fw.param("HOVER_THR")) < 30  # around the hover
    phases = []
    for _ in range(60):
        b.run(0.05, rc_on=False)
        phases.append(b.fw.state.fs.phase)
    assert lib.FS_TOUCHDOWN in phases and phases[-1] == lib.FS_LANDED
    assert not b.fw.armed and b.fw.esc() == (1000, 1000, 1000, 1000)
    texts = [e for e in b.fw.events() if e[0] == lib.FC_EVT_FAILSAFE]
    assert [a & 15 for _, a in texts] == [lib.FS_GUARD, lib.FS_LANDING, lib.FS_TOUCHDOWN,
                                          lib.FS_LANDED]
    # Signal back: arming stays refused for a second, then works again.
    b.run(0.5, (1500, 1500, 1000, 1500), rc_on=True)
    b.arm()
    assert b.fw.armed  # the gesture itself lasts 1.5 s


def test_stick_glitch_in_flight_does_nothing_and_disarm_needs_the_ground():
    b = Bench()
    b.run(2.5)
    b.arm()
    b.run(1.0, (1500, 1500, 1500, 1500))
    b.run(0.02, (1500, 1500, 1000, 2000))  # one receiver frame of the disarm gesture
    b.run(1.0, (1500, 1500, 1500, 1500))
    assert b.fw.armed
    b.run(2.0, (1500, 1500, 1000, 2000))  # held: on the bench the land detector says landed
    assert not b.fw.armed


def test_ground_station_disarm_in_flight_refused_without_the_force_code():
    b = Bench()
    b.run(2.5)
    b.arm()
    b.run(1.0, (1500, 1500, 1500, 1500))
    b.fw.events()
    assert lib.fc_arm_request(False, 0.0, b.t) == lib.ARM_REFUSED_FLYING
    assert b.fw.armed and (lib.FC_EVT_DISARM_REFUSED, 1) in b.fw.events()
    assert lib.fc_arm_request(False, 21196.0, b.t) == lib.ARM_OK
    assert not b.fw.armed
    # On the ground (throttle low, still) a plain disarm is fine.
    b.run(0.5, (1500, 1500, 1000, 1500))
    assert lib.fc_arm_request(True, 0.0, b.t) == lib.ARM_OK
    b.run(0.5, (1500, 1500, 1000, 1500))
    assert lib.fc_arm_request(False, 0.0, b.t) == lib.ARM_OK


def test_arming_refused_below_bat_low_with_the_reason():
    b = Bench()
    b.fw.set_adc(round(10.2 / 0.0163))
    b.run(2.5)
    b.arm()
    assert not b.fw.armed
    assert (lib.FC_EVT_ARM_REFUSED, lib.ARM_REFUSED_BATTERY) in b.fw.events()
    assert lib.fc_arm_request(True, 0.0, b.t) == lib.ARM_REFUSED_BATTERY


def test_crash_check_stops_the_motors():
    b = Bench()
    b.run(2.5)
    b.arm()
    b.run(1.0, (1500, 1500, 1500, 1500))
    # Rolling at 60 deg/s, the estimate goes past 30 deg from the level setpoint and stays.
    b.fw.set_imu_bytes(struct.pack(">7h", 0, 0, 4096, 0, round(60 * 65.5), 0, 0))
    b.run(1.0)
    b.fw.set_imu_bytes(LEVEL)  # beyond 30 deg since 0.5 s of rolling: 2 s more to go
    b.run(1.3)
    assert b.fw.armed
    b.run(0.4)
    assert not b.fw.armed and b.fw.esc() == (1000, 1000, 1000, 1000)
    assert any(e[0] == lib.FC_EVT_CRASH for e in b.fw.events())


def test_imu_failure_in_flight_stops_motors():
    b = Bench()
    b.run(2.5)
    b.arm()
    b.run(0.5, (1500, 1500, 1500, 1500))
    assert b.fw.armed
    b.fw.i2c_fault(0x68, "timeout", count=1000)
    b.run(0.2)
    assert not b.fw.armed and b.fw.esc() == (1000, 1000, 1000, 1000)
    cut = (lib.FC_IMU_REPORTED_CUT << 4) | lib.IMUH_CAUSE_BUS
    assert (lib.FC_EVT_IMU_HEALTH, cut) in b.fw.events()


def test_low_battery_event_and_led():
    b = Bench()
    b.fw.set_adc(round(10.0 / 0.0163))
    b.run(5.0)
    assert b.fw.state.bat.low and b.fw.state.led_state == lib.FC_LED_LOW_BATTERY
    assert (lib.FC_EVT_LOW_BATTERY, 0) in b.fw.events()


def test_led_patterns_distinct():
    def pattern(state):
        return tuple(lib.status_led_pattern(state, ms)
                     for ms in range(0, lib.STATUS_LED_CYCLE_MS, 10))

    pats = {s: pattern(s) for s in (lib.FC_LED_CALIBRATING, lib.FC_LED_READY, lib.FC_LED_ARMED,
                                    lib.FC_LED_LOW_BATTERY, lib.FC_LED_FAULT)}
    assert len(set(pats.values())) == 5
    assert all(pats[lib.FC_LED_ARMED])


def test_loop_statistics():
    b = Bench()
    lib.fc_loop_record(3000, 1)
    lib.fc_loop_record(9000, 3)
    s = b.fw.state
    assert s.overruns == 2 and s.busy_max == 9000 and s.busy_last == 9000
    assert 0 < lib.fc_busy_mean() < 9000
