"""Offboard attitude setpoints (SET_ATTITUDE_TARGET) through the native firmware."""

from __future__ import annotations

import math

import pytest
from mav_harness import Gcs, boot, mav

from megafc._fc import lib

MASK_ATT_YAW = 0x07  # roll/pitch rates ignored, yaw from the quaternion
MASK_YAW_RATE = 0x03  # roll/pitch rates ignored, body yaw rate used


def quat(roll: float, pitch: float, yaw: float) -> list[float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def setpoint(g: Gcs, q, thrust: float = 0.5, mask: int = MASK_ATT_YAW, yaw_rate: float = 0.0):
    g.send(g.link.set_attitude_target_encode(0, 1, 1, mask, q, 0, 0, yaw_rate, thrust))


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(2.5)
    g.msgs.clear()
    return g


def enter(g: Gcs) -> None:
    assert g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    ack = g.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    lib.FC_MODE_OFFBOARD)
    assert ack.result == mav.MAV_RESULT_ACCEPTED


def test_refused_while_disarmed(gcs: Gcs):
    setpoint(gcs, quat(0.1, 0, 0))
    assert gcs.wait_type("STATUSTEXT").text == "Offboard setpoint refused: not armed"
    ack = gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, lib.FC_MODE_OFFBOARD)
    assert ack.result == mav.MAV_RESULT_DENIED


def test_tracks_setpoint_and_reports_mode(gcs: Gcs):
    enter(gcs)
    hb = gcs.wait_type("HEARTBEAT", timeout=1.5)
    assert hb.custom_mode == lib.FC_MODE_OFFBOARD == 20  # ArduCopter GUIDED_NOGPS
    for _ in range(10):
        setpoint(gcs, quat(math.radians(10), math.radians(-5), 0), thrust=0.4)
        gcs.tick(5)
    sp = gcs.fw.state.sp
    assert sp.roll == pytest.approx(math.radians(10), abs=1e-4)
    assert sp.pitch == pytest.approx(math.radians(-5), abs=1e-4)
    assert sp.throttle == pytest.approx(1400.0)
    t = gcs.wait_type("ATTITUDE_TARGET", timeout=0.5)
    assert t.thrust == pytest.approx(0.4, abs=1e-3)
    assert t.type_mask == MASK_ATT_YAW


def test_yaw_rate_mask_and_tilt_clamp(gcs: Gcs):
    enter(gcs)
    setpoint(gcs, quat(math.radians(50), 0, 0), mask=MASK_YAW_RATE, yaw_rate=0.5)
    gcs.tick(5)
    sp = gcs.fw.state.sp
    assert sp.roll == pytest.approx(math.radians(30), abs=1e-3)  # OFFB_MAX_TILT
    assert sp.yaw_rate == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("q", "thrust", "mask", "reason"),
    [([1.0, 0.1, 0, 0], 0.5, MASK_ATT_YAW, "quaternion not unit"),
     ([math.nan, 0, 0, 0], 0.5, MASK_ATT_YAW, "not finite"),
     ([1.0, 0, 0, 0], math.inf, MASK_ATT_YAW, "not finite"),
     ([1.0, 0, 0, 0], 0.5, 0x00, "type mask unsupported"),
     ([1.0, 0, 0, 0], 0.5, 0x87, "type mask unsupported")],
)
def test_invalid_setpoints_refused(gcs: Gcs, q, thrust, mask, reason):
    enter(gcs)
    gcs.msgs.clear()
    setpoint(gcs, q, thrust=thrust, mask=mask)
    t = gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and "setpoint" in m.text)
    assert t.text == f"Offboard setpoint refused: {reason}"
    assert gcs.fw.state.offb.have is False


def test_watchdog_hands_back(gcs: Gcs):
    enter(gcs)
    setpoint(gcs, quat(0.1, 0, 0))
    gcs.run(0.3)
    assert gcs.fw.state.mode == lib.FC_MODE_OFFBOARD
    gcs.run(0.4)  # OFFB_TIMEOUT 0.5 s without a setpoint
    assert gcs.fw.state.mode == lib.FC_MODE_STABILIZE
    assert "Offboard lost: setpoint timeout" in gcs.texts()
