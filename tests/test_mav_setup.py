"""Setup commands in the firmware: motor test, ESC calibration, six-position accelerometer
calibration, receiver map, reboot -- driven over MAVLink as a ground station drives them."""

from __future__ import annotations

import math
import struct

import pytest
from mav_harness import Gcs, boot, mav

from megafc._fc import ffi, lib

OFF = (1000, 1000, 1000, 1000)
ACCELCAL_POS = 42429


class SetupGcs(Gcs):
    """A ground station that sends its HEARTBEAT every second, as MAVProxy does."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.heartbeats = True
        self._next_hb = 0.0

    def tick(self, n: int = 1) -> None:
        for _ in range(n):
            if self.heartbeats and self.t >= self._next_hb:
                self._next_hb = self.t + 1.0
                self.send(self.link.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                                     0, 0, 0))
            super().tick()


@pytest.fixture()
def gcs() -> SetupGcs:
    g = SetupGcs(boot())
    g.run(2.5)  # past the start-up gyro calibration
    g.msgs.clear()
    return g


def texts_after(g: Gcs, seconds: float = 0.1) -> list[str]:
    g.run(seconds)
    return g.texts()


# ---- motor test -------------------------------------------------------------------------------
def test_motor_test_runs_one_motor_then_stops_at_timeout(gcs: SetupGcs):
    ack = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 2, 0, 10, 0.5, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.run(0.1)
    assert gcs.fw.esc() == (1000, 1100, 1000, 1000)  # motor 2 at 10 %
    assert "Motor test: motor 2 at 1100 us" in gcs.texts()
    gcs.run(0.5)
    assert gcs.fw.esc() == OFF
    assert "Motor test ended: done, 1000 us" in gcs.texts()
    assert lib.mav_setup_state().mtest.phase == lib.MTEST_IDLE


def test_motor_test_sequence_and_pwm_type(gcs: SetupGcs):
    ack = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 1, 1120, 0.3, 4, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    seen = []
    for _ in range(round(1.3 / 0.004)):
        gcs.tick()
        e = gcs.fw.esc()
        if e != OFF and (not seen or seen[-1] != e):
            seen.append(e)
    assert seen == [(1120, 1000, 1000, 1000), (1000, 1120, 1000, 1000),
                    (1000, 1000, 1120, 1000), (1000, 1000, 1000, 1120)]
    assert gcs.fw.esc() == OFF


@pytest.mark.parametrize("params,result,reason", [
    ((5, 0, 10, 1, 0, 0), "DENIED", "bad motor number"),
    ((0, 0, 10, 1, 0, 0), "DENIED", "bad motor number"),
    ((3, 0, 10, 1, 3, 0), "DENIED", "bad motor number"),  # 3..5: past motor 4
    ((1, 0, 16, 1, 0, 0), "DENIED", "throttle above MOT_TEST_MAX"),
    ((1, 1, 1200, 1, 0, 0), "DENIED", "throttle above MOT_TEST_MAX"),
    ((1, 0, -5, 1, 0, 0), "DENIED", "throttle above MOT_TEST_MAX"),
    ((1, 2, 0, 1, 0, 0), "UNSUPPORTED", "throttle type"),
    ((1, 0, 10, 0, 0, 0), "DENIED", "bad timeout"),
    ((1, 0, 10, 31, 0, 0), "DENIED", "bad timeout"),
])
def test_motor_test_refusals(gcs: SetupGcs, params, result, reason):
    ack = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, *params)
    assert ack.result == getattr(mav, f"MAV_RESULT_{result}")
    assert f"Motor test refused: {reason}" in texts_after(gcs)
    gcs.run(0.2)
    assert gcs.fw.esc() == OFF


def test_motor_test_refused_armed_without_link_and_with_throttle(gcs: SetupGcs):
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    ack = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 1, 0, 0)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert "Motor test refused: armed" in texts_after(gcs)
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    gcs.rc.set((1500, 1500, 1300, 1500, 1000))
    gcs.run(0.1)
    ack = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 1, 0, 0)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert "Motor test refused: throttle not low" in texts_after(gcs)
    g = Gcs(boot())  # a client that never sends a HEARTBEAT
    g.run(2.5)
    ack = g.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 1, 0, 0)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert "Motor test refused: no GCS heartbeat" in texts_after(g)


def test_motor_test_stops_on_link_loss(gcs: SetupGcs):
    assert gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 20, 0, 0).result == 0
    gcs.run(1.0)
    assert gcs.fw.esc()[0] == 1100
    gcs.heartbeats = False
    t0 = gcs.t
    while gcs.fw.esc() != OFF and gcs.t < t0 + 6:
        gcs.tick()
    assert gcs.fw.esc() == OFF
    assert 2.0 <= gcs.t - t0 <= 3.1  # MAV_SETUP_LINK_US after the last heartbeat
    assert "Motor test ended: link lost, 1000 us" in texts_after(gcs)


def test_motor_test_stops_on_arming_attempts(gcs: SetupGcs):
    assert gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 20, 0, 0).result == 0
    gcs.run(0.2)
    gcs.rc.set((1500, 1500, 1300, 1500, 1000))  # throttle up also stops: next start instead
    gcs.rc.set((1500, 1500, 1000, 1000, 1000))  # the arming gesture's first half
    gcs.run(0.3)
    assert gcs.fw.esc() == OFF
    assert "Motor test ended: arming attempt, 1000 us" in gcs.texts()
    gcs.rc.set((1500, 1500, 1000, 1500, 1000))
    gcs.run(0.1)
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    gcs.msgs.clear()
    assert gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 20, 0, 0).result == 0
    gcs.run(0.1)
    # an arm command that the checks refuse still ends the test
    gcs.rc.set((1500, 1500, 1000, 1500, 1000))
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0, 0, 0, 0, 0)
    gcs.run(0.1)
    assert gcs.fw.esc() in (OFF, (1100, 1100, 1100, 1100))
    assert "Motor test ended: arming attempt, 1000 us" in gcs.texts()
    if ack.result == 0:
        gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    gcs.run(0.1)
    assert gcs.fw.esc() == OFF


def test_motor_test_stops_when_throttle_raised(gcs: SetupGcs):
    assert gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 3, 0, 5, 20, 0, 0).result == 0
    gcs.run(0.1)
    assert gcs.fw.esc()[2] == 1050
    gcs.rc.set((1500, 1500, 1400, 1500, 1000))
    gcs.run(0.1)
    assert gcs.fw.esc() == OFF
    assert "Motor test ended: throttle raised, 1000 us" in gcs.texts()


# ---- ESC calibration --------------------------------------------------------------------------
def esc_request(g: Gcs):
    return g.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, 0, 1)


def esc_confirm(g: Gcs, nonce: float):
    return g.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, nonce, 1)


def test_esc_calibration_high_then_low(gcs: SetupGcs):
    ack = esc_request(gcs)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and ack.result_param2 != 0
    gcs.run(0.5)
    assert gcs.fw.esc() == OFF  # nothing before the confirmation
    assert "ESC cal: props off? Confirm within 15 s" in gcs.texts()
    assert esc_confirm(gcs, ack.result_param2 ^ 1).result == mav.MAV_RESULT_DENIED
    gcs.run(0.2)
    assert gcs.fw.esc() == OFF
    assert "ESC cal ended: stopped, 1000 us" in gcs.texts()  # a wrong number ends it
    assert esc_confirm(gcs, ack.result_param2).result == mav.MAV_RESULT_DENIED
    ack = esc_request(gcs)
    assert esc_confirm(gcs, ack.result_param2).result == mav.MAV_RESULT_ACCEPTED
    gcs.run(0.2)
    assert gcs.fw.esc() == (2000, 2000, 2000, 2000)  # ESC_LIMIT
    assert "ESC cal: high 2000 us, connect battery" in gcs.texts()
    gcs.run(3.0)
    assert gcs.fw.esc() == (2000, 2000, 2000, 2000)
    assert esc_confirm(gcs, ack.result_param2).result == mav.MAV_RESULT_ACCEPTED
    gcs.run(0.1)
    assert gcs.fw.esc() == OFF
    gcs.run(4.1)
    assert "ESC cal ended: done, 1000 us" in gcs.texts()
    assert lib.mav_setup_state().mtest.phase == lib.MTEST_IDLE


def test_esc_calibration_abort(gcs: SetupGcs):
    ack = esc_request(gcs)
    esc_confirm(gcs, ack.result_param2)
    gcs.run(0.5)
    assert gcs.fw.esc() == (2000, 2000, 2000, 2000)
    assert esc_confirm(gcs, -1).result == mav.MAV_RESULT_ACCEPTED
    gcs.run(0.05)
    assert gcs.fw.esc() == OFF
    assert "ESC cal ended: stopped, 1000 us" in gcs.texts()


def test_esc_calibration_high_phase_times_out_to_1000(gcs: SetupGcs):
    ack = esc_request(gcs)
    esc_confirm(gcs, ack.result_param2)
    gcs.run(29.0)
    assert gcs.fw.esc() == (2000, 2000, 2000, 2000)
    gcs.run(1.2)
    assert gcs.fw.esc() == OFF  # never longer than MTEST_ESC_HIGH_US
    assert "ESC cal: low pulse" in gcs.texts()


def test_esc_calibration_unconfirmed_request_lapses(gcs: SetupGcs):
    ack = esc_request(gcs)
    gcs.run(15.2)
    assert "ESC cal ended: not confirmed" in gcs.texts()
    assert esc_confirm(gcs, ack.result_param2).result == mav.MAV_RESULT_DENIED
    gcs.run(0.5)
    assert gcs.fw.esc() == OFF


def test_esc_calibration_aborts_on_throttle_link_and_arming(gcs: SetupGcs):
    for abort in ("throttle", "link", "arm"):
        gcs.heartbeats = True
        gcs.rc.set((1500, 1500, 1000, 1500, 1000))
        gcs.run(1.5)
        gcs.msgs.clear()
        ack = esc_request(gcs)
        assert esc_confirm(gcs, ack.result_param2).result == 0, abort
        gcs.run(0.2)
        assert gcs.fw.esc() == (2000, 2000, 2000, 2000)
        if abort == "throttle":
            gcs.rc.set((1500, 1500, 1300, 1500, 1000))
            gcs.run(0.2)
            want = "throttle raised"
        elif abort == "link":
            gcs.heartbeats = False
            gcs.run(3.2)
            want = "link lost"
        else:
            gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            gcs.run(0.1)
            gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
            gcs.run(0.1)
            want = "arming attempt"
        assert gcs.fw.esc() == OFF, abort
        assert f"ESC cal ended: {want}, 1000 us" in gcs.texts(), abort


def test_esc_calibration_refusals(gcs: SetupGcs):
    gcs.rc.set((1500, 1500, 1200, 1500, 1000))
    gcs.run(0.1)
    assert esc_request(gcs).result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert "ESC cal refused: throttle not low" in texts_after(gcs)
    gcs.rc.set((1500, 1500, 1000, 1500, 1000))
    gcs.run(0.1)
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert esc_request(gcs).result == mav.MAV_RESULT_DENIED
    assert "ESC cal refused: armed" in texts_after(gcs)
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert esc_confirm(gcs, 1234).result == mav.MAV_RESULT_DENIED  # nothing pending
    assert "ESC cal refused: no matching request" in texts_after(gcs)


# ---- accelerometer calibration ----------------------------------------------------------------
# body-axis specific force (g) in each position: level, left, right, nose down, nose up, back
POSITIONS = [(0, 0, -1), (0, 1, 0), (0, -1, 0), (-1, 0, 0), (1, 0, 0), (0, 0, 1)]
BIAS = (0.04, -0.03, 0.06)   # g, body axes
SCALE = (1.03, 0.97, 1.02)   # sensor gain


def placed(body_g, tilt_deg=0.0):
    """The specific force of a position placed with an error: a small rotation about the body
    x and y axes."""
    t = math.radians(tilt_deg)
    x, y, z = body_g
    y, z = y * math.cos(t) - z * math.sin(t), y * math.sin(t) + z * math.cos(t)
    x, z = x * math.cos(t) + z * math.sin(t), -x * math.sin(t) + z * math.cos(t)
    return x, y, z


def imu_bytes(body_g, tilt_deg=0.0):
    """MPU registers for a body-axis specific force through the distortion above."""
    x, y, z = placed(body_g, tilt_deg)
    raw = [(v * s + b) for v, s, b in zip((x, y, z), SCALE, BIAS, strict=True)]
    counts = (round(raw[0] * 4096), round(-raw[1] * 4096), round(-raw[2] * 4096))
    return struct.pack(">7h", *counts, 0, 0, 0, 0)


def run_accelcal(g: SetupGcs, answer: str, tilt_deg: float = 0.0) -> list[float]:
    """Places the vehicle as asked and answers; returns the positions the board asked for."""
    asked: list[float] = []
    g.msgs.clear()
    ack = g.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    def request(m) -> bool:
        return m.get_type() == "COMMAND_LONG" and m.command == ACCELCAL_POS and (
            not asked or m.param1 != asked[-1])

    done = 0  # messages already looked at
    for _ in range(8):
        old = [m for m in g.msgs[done:] if request(m)]
        m = old[0] if old else g.wait(request, 3.0)
        done = g.msgs.index(m) + 1
        asked.append(m.param1)
        if m.param1 > 6:
            break
        pos = int(m.param1)
        g.fw.set_imu_bytes(imu_bytes(POSITIONS[pos - 1], tilt_deg if pos % 2 else -tilt_deg))
        g.run(0.3)
        if answer == "ack":  # MAVProxy: COMMAND_ACK(step, 1)
            g.send(g.link.command_ack_encode(pos, 1))
        else:  # QGroundControl / Mission Planner: the position back as a command
            assert g.command(ACCELCAL_POS, pos).result == mav.MAV_RESULT_ACCEPTED
        g.run(1.3)
    return asked


@pytest.mark.parametrize("answer,tilt", [("ack", 0.0), ("command", 4.0)])
def test_accelcal_six_positions_recover_offset_and_scale(gcs: SetupGcs, answer, tilt):
    asked = run_accelcal(gcs, answer, tilt)
    assert asked == [1, 2, 3, 4, 5, 6, 16777215]
    texts = gcs.texts()
    assert "Place vehicle level and press any key." in texts
    assert "Place vehicle on its BACK and press any key." in texts
    assert any(t.startswith("Accel calibrated, saved") for t in texts), texts
    for i, axis in enumerate("XYZ"):
        assert gcs.fw.param(f"ACC_OFS_{axis}") == pytest.approx(BIAS[i], abs=2e-3), axis
        # a calibrated reading = (raw - ofs) * scl: scl undoes the sensor gain
        assert gcs.fw.param(f"ACC_SCL_{axis}") * SCALE[i] == pytest.approx(1.0, abs=2e-3), axis
    # the level position (as placed, tilt included: it defines level, like the level trim)
    # now reads 1 g straight down
    gcs.fw.set_imu_bytes(imu_bytes((0, 0, -1), tilt))
    gcs.run(0.1)
    acc = ffi.new("float[3]")
    lib.fc_acc_mps2(acc)
    assert acc[0] == pytest.approx(0, abs=0.03) and acc[1] == pytest.approx(0, abs=0.03)
    assert acc[2] == pytest.approx(9.80665 * placed((0, 0, -1), tilt)[2], abs=0.03)
    # saved: a reboot keeps them
    f2 = boot(erase=False)
    assert f2.param("ACC_SCL_X") == pytest.approx(gcs.fw.param("ACC_SCL_X"))


def test_accelcal_wrong_position_fails(gcs: SetupGcs):
    gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    gcs.run(0.3)
    gcs.send(gcs.link.command_ack_encode(1, 1))  # level: fine (fixture is level)
    gcs.run(1.5)
    gcs.send(gcs.link.command_ack_encode(2, 1))  # "left side" but still level
    m = gcs.wait(lambda m: m.get_type() == "COMMAND_LONG" and m.param1 > 6, 3.0)
    assert m.param1 == 16777216
    assert "Accel cal FAILED: wrong position" in texts_after(gcs)
    assert gcs.fw.param("ACC_SCL_X") == 1.0


def test_accelcal_refusals_and_arming_blocked(gcs: SetupGcs):
    assert gcs.command(ACCELCAL_POS, 1).result == mav.MAV_RESULT_DENIED  # not calibrating
    assert "Accel cal: not waiting for position 1" in texts_after(gcs)
    gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED  # calibrating
    assert gcs.command(ACCELCAL_POS, 3).result == mav.MAV_RESULT_DENIED  # asked for 1
    ack = gcs.command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 1, 0, 0)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    g = SetupGcs(boot())
    g.run(0.5)  # start-up gyro calibration still running
    ack = g.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert "Accel cal refused: gyro calibrating" in texts_after(g)


def test_accelcal_times_out_without_answers(gcs: SetupGcs):
    gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    gcs.run(59.0)
    n = sum(1 for m in gcs.of_type("COMMAND_LONG") if m.param1 == 1)
    assert 50 <= n <= 62  # repeated about once a second while unanswered
    gcs.run(1.5)
    assert "Accel cal FAILED: timeout" in gcs.texts()


# ---- receiver map -----------------------------------------------------------------------------
def test_rc_map_endpoints_centre_and_reversal(gcs: SetupGcs):
    for name, v in (("RC_ROLL_MIN", 1100), ("RC_ROLL_CTR", 1520), ("RC_ROLL_MAX", 1900),
                    ("RC_THR_MIN", 1100), ("RC_THR_MAX", 1900), ("RC_REV", 8)):
        gcs.param_set(name, v)
    gcs.run(0.1)
    for raw, want in ((1100, 1000), (1520, 1500), (1900, 2000), (1310, 1250), (1710, 1750),
                      (950, 1000), (2100, 2000)):
        gcs.rc.set((raw, 1500, 1500, 1500, 1000))
        gcs.run(0.05)
        assert lib.fc_rc_us(lib.RC_CH_ROLL) == want, raw
    for raw, want in ((1100, 1000), (1500, 1500), (1900, 2000), (1050, 1000)):
        gcs.rc.set((1500, 1500, raw, 1500, 1000))
        gcs.run(0.05)
        assert lib.fc_rc_us(lib.RC_CH_THROTTLE) == want, raw
    gcs.rc.set((1500, 1500, 1100, 1200, 1000))  # yaw reversed: 1200 reads as 1800
    gcs.run(0.05)
    assert lib.fc_rc_us(lib.RC_CH_YAW) == 1800
    # RC_CHANNELS keeps the raw widths (what a calibration measures)
    rc = gcs.wait_type("RC_CHANNELS", timeout=0.5)
    assert (rc.chan1_raw, rc.chan3_raw, rc.chan4_raw) == (1500, 1100, 1200)


def test_rc_map_gives_full_stick_and_exact_centre(gcs: SetupGcs):
    # a receiver spanning 1120..1880 with its centre at 1490
    for name, v in (("RC_PITCH_MIN", 1120), ("RC_PITCH_CTR", 1490), ("RC_PITCH_MAX", 1880)):
        gcs.param_set(name, v)
    gcs.run(0.1)
    gcs.rc.set((1500, 1490, 1000, 1500, 1000))
    gcs.run(0.05)
    assert gcs.fw.state.sp.pitch == 0.0
    gcs.rc.set((1500, 1880, 1000, 1500, 1000))
    gcs.run(0.05)
    assert gcs.fw.state.sp.pitch == pytest.approx(-math.radians(gcs.fw.param("ANGLE_MAX")))


# ---- reboot -----------------------------------------------------------------------------------
def test_reboot_disarmed_only(gcs: SetupGcs):
    hal = gcs.fw.hal
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert "Reboot refused: armed" in texts_after(gcs)
    assert hal.reboots == 0
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert gcs.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 3).result == \
        mav.MAV_RESULT_UNSUPPORTED  # bootloader
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert hal.reboots == 0  # the ACK goes out first
    gcs.run(0.3)
    assert hal.reboots == 1 and "Rebooting" in gcs.texts()


def test_setup_state_visible_to_cffi():
    s = lib.mav_setup_state()
    assert ffi.typeof(s).cname == "mav_setup_t *"
