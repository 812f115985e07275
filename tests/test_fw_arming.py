"""The chapter-4 arming machine and the failsafe phases, as plain functions."""

from __future__ import annotations

import pytest

from megafc._fc import ffi, lib


def inputs(thr=1000, yaw=1500, rc_ok=True, calibrating=False, sensor_ok=True, failsafe=False):
    i = ffi.new("arm_input_t *")
    i.throttle, i.yaw, i.rc_ok = thr, yaw, rc_ok
    i.calibrating, i.sensor_ok, i.failsafe = calibrating, sensor_ok, failsafe
    return i


def new_arm():
    a = ffi.new("arm_t *")
    lib.arm_init(a)
    return a


def gesture(a, **kw):
    """Throttle low + yaw left, then yaw centre: returns the events."""
    e1 = lib.arm_update(a, inputs(yaw=1000, **kw), 0)
    e2 = lib.arm_update(a, inputs(yaw=1500, **kw), 4000)
    return e1, e2


def test_gesture_arms_then_yaw_right_disarms():
    a = new_arm()
    assert lib.arm_update(a, inputs(yaw=1000), 0) == lib.ARM_EVT_NONE
    assert a.state == lib.ARM_STARTING
    assert lib.arm_update(a, inputs(yaw=1500), 4000) == lib.ARM_EVT_ARMED
    assert lib.arm_is_armed(a) and a.armed_at_us == 4000
    # Yaw right with the throttle up does nothing; with the throttle low it disarms.
    assert lib.arm_update(a, inputs(thr=1400, yaw=2000), 8000) == lib.ARM_EVT_NONE
    assert lib.arm_update(a, inputs(thr=1000, yaw=2000), 12000) == lib.ARM_EVT_DISARMED
    assert a.state == lib.ARM_DISARMED


def test_yaw_left_held_does_not_arm():
    a = new_arm()
    for k in range(100):
        assert lib.arm_update(a, inputs(yaw=1000), k * 4000) == lib.ARM_EVT_NONE
    assert a.state == lib.ARM_STARTING


def test_throttle_raised_mid_gesture_restarts():
    a = new_arm()
    lib.arm_update(a, inputs(yaw=1000), 0)
    lib.arm_update(a, inputs(thr=1300, yaw=1000), 4000)
    assert a.state == lib.ARM_DISARMED
    assert lib.arm_update(a, inputs(yaw=1500), 8000) == lib.ARM_EVT_NONE


@pytest.mark.parametrize(("kw", "reason"), [
    ({"calibrating": True}, "ARM_REFUSED_CALIBRATING"),
    ({"sensor_ok": False}, "ARM_REFUSED_SENSOR"),
    ({"failsafe": True}, "ARM_REFUSED_FAILSAFE"),
])
def test_gesture_refusals(kw, reason):
    a = new_arm()
    _, e2 = gesture(a, **kw)
    assert e2 == lib.ARM_EVT_REFUSED
    assert a.last_refusal == getattr(lib, reason)
    assert not lib.arm_is_armed(a) and a.refusals == 1


def test_stale_rc_never_completes_a_gesture():
    a = new_arm()
    lib.arm_update(a, inputs(yaw=1000), 0)
    assert lib.arm_update(a, inputs(yaw=1500, rc_ok=False), 4000) == lib.ARM_EVT_NONE
    assert a.state == lib.ARM_DISARMED


def test_request_runs_same_checks():
    a = new_arm()
    assert lib.arm_request(a, True, inputs(thr=1500), 0) == lib.ARM_REFUSED_THROTTLE
    assert lib.arm_request(a, True, inputs(calibrating=True), 0) == lib.ARM_REFUSED_CALIBRATING
    assert lib.arm_request(a, True, inputs(sensor_ok=False), 0) == lib.ARM_REFUSED_SENSOR
    # No receiver: refused too (the receiver failsafe would otherwise start its descent).
    assert lib.arm_request(a, True, inputs(rc_ok=False), 0) == lib.ARM_REFUSED_RC
    assert not lib.arm_is_armed(a)
    assert lib.arm_request(a, True, inputs(), 0) == lib.ARM_OK
    assert lib.arm_is_armed(a)
    assert lib.arm_request(a, False, inputs(), 0) == lib.ARM_OK
    assert not lib.arm_is_armed(a)


def new_fs():
    f = ffi.new("fs_t *")
    lib.fs_init(f)
    return f


def test_failsafe_short_dropout_recovers():
    f = new_fs()
    assert lib.fs_update(f, True, True, 0, 1.0, 10.0) == lib.FS_IDLE
    assert lib.fs_update(f, False, True, 100_000, 1.0, 10.0) == lib.FS_GUARD
    assert lib.fs_update(f, True, True, 500_000, 1.0, 10.0) == lib.FS_IDLE
    assert f.events == 1


def test_failsafe_guard_landing_landed_then_recovery_hold():
    f = new_fs()
    lib.fs_update(f, True, True, 0, 1.0, 10.0)
    lib.fs_update(f, False, True, 1000, 1.0, 10.0)
    assert lib.fs_update(f, False, True, 1_001_000, 1.0, 10.0) == lib.FS_LANDING
    # The signal coming back mid-descent does not hand control back.
    assert lib.fs_update(f, True, True, 2_000_000, 1.0, 10.0) == lib.FS_LANDING
    assert lib.fs_update(f, True, True, 11_001_000, 1.0, 10.0) == lib.FS_LANDED
    assert lib.fs_blocks_arming(f, 11_001_000)
    # Disarmed (the core cuts at LANDED); the signal has been back > 1 s: arming allowed again.
    assert lib.fs_update(f, True, False, 11_500_000, 1.0, 10.0) == lib.FS_IDLE
    assert not lib.fs_blocks_arming(f, 11_500_000)


def test_failsafe_needs_a_second_of_signal_before_rearming():
    f = new_fs()
    lib.fs_update(f, False, True, 0, 0.0, 0.0)
    lib.fs_update(f, False, True, 4000, 0.0, 0.0)
    lib.fs_update(f, False, True, 8000, 0.0, 0.0)
    assert f.phase == lib.FS_LANDED
    lib.fs_update(f, True, False, 100_000, 0.0, 0.0)
    assert lib.fs_update(f, True, False, 600_000, 0.0, 0.0) == lib.FS_LANDED
    assert lib.fs_update(f, True, False, 1_200_000, 0.0, 0.0) == lib.FS_IDLE


def test_failsafe_not_engaged_while_disarmed():
    f = new_fs()
    assert lib.fs_update(f, False, False, 0, 1.0, 10.0) == lib.FS_IDLE
