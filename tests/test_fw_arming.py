"""The chapter-4 arming machine with hold times and disarm guards, and the failsafe phases."""

from __future__ import annotations

import pytest

from megafc._fc import ffi, lib

HOLD_US = 1_000_000
FORCE = 21196.0


def inputs(thr=1000, yaw=1500, rc_ok=True, calibrating=False, sensor_ok=True, failsafe=False,
           battery_low=False, landed=True, hold_us=HOLD_US):
    i = ffi.new("arm_input_t *")
    i.throttle, i.yaw, i.rc_ok = thr, yaw, rc_ok
    i.calibrating, i.sensor_ok, i.failsafe = calibrating, sensor_ok, failsafe
    i.battery_low, i.landed, i.hold_us = battery_low, landed, hold_us
    return i


def new_arm():
    a = ffi.new("arm_t *")
    lib.arm_init(a)
    return a


def hold(a, seconds, t0=0, **kw):
    """Feed one input every 4 ms for `seconds`; returns (events, time after)."""
    events = []
    t = t0
    for _ in range(round(seconds / 0.004)):
        events.append(lib.arm_update(a, inputs(**kw), t))
        t += 4000
    return events, t


def gesture(a, t0=0, **kw):
    """Throttle low + yaw left held past the hold time, then yaw centre: returns the events."""
    ev, t = hold(a, 1.1, t0, yaw=1000, **kw)
    return ev, lib.arm_update(a, inputs(yaw=1500, **kw), t), t + 4000


def test_gesture_arms_after_the_hold_then_held_yaw_right_disarms_on_the_ground():
    a = new_arm()
    ev, t = hold(a, 0.9, yaw=1000)
    assert a.state == lib.ARM_DISARMED and set(ev) == {lib.ARM_EVT_NONE}  # not held long enough
    ev, t = hold(a, 0.2, t, yaw=1000)
    assert a.state == lib.ARM_STARTING
    assert lib.arm_update(a, inputs(yaw=1500), t) == lib.ARM_EVT_ARMED
    assert lib.arm_is_armed(a) and a.armed_at_us == t
    # Yaw right with the throttle up does nothing; with the throttle low held 1 s it disarms.
    ev, t = hold(a, 2.0, t, thr=1400, yaw=2000)
    assert lib.arm_is_armed(a)
    ev, t = hold(a, 0.9, t, yaw=2000)
    assert lib.arm_is_armed(a)
    ev, t = hold(a, 0.2, t, yaw=2000)
    assert lib.ARM_EVT_DISARMED in ev and a.state == lib.ARM_DISARMED


def test_one_frame_glitches_of_either_gesture_do_nothing():
    a = new_arm()
    t = 0
    for _ in range(20):  # repeated 20 ms glitches with centre in between never arm
        _, t = hold(a, 0.02, t, yaw=1000)
        _, t = hold(a, 0.2, t, yaw=1500)
    assert a.state == lib.ARM_DISARMED
    _, arm_ev, t = gesture(a, t)
    assert arm_ev == lib.ARM_EVT_ARMED
    for _ in range(20):  # the disarm gesture for one receiver frame, in flight or not
        ev, t = hold(a, 0.02, t, yaw=2000, landed=False)
        _, t = hold(a, 0.2, t, thr=1500, landed=False)
        assert set(ev) == {lib.ARM_EVT_NONE}
    assert lib.arm_is_armed(a)


def test_stick_disarm_in_flight_is_refused_once_then_happens_when_landed():
    a = new_arm()
    gesture(a)
    ev, t = hold(a, 3.0, 2_000_000, yaw=2000, landed=False)
    assert ev.count(lib.ARM_EVT_DISARM_REFUSED) == 1 and lib.arm_is_armed(a)
    assert a.last_refusal == lib.ARM_REFUSED_FLYING
    ev, t = hold(a, 0.1, t, yaw=2000, landed=True)  # the land detector confirms: now it goes
    assert lib.ARM_EVT_DISARMED in ev and not lib.arm_is_armed(a)


def test_throttle_raised_mid_gesture_restarts():
    a = new_arm()
    _, t = hold(a, 1.1, yaw=1000)
    lib.arm_update(a, inputs(thr=1300, yaw=1000), t)
    assert a.state == lib.ARM_DISARMED
    assert lib.arm_update(a, inputs(yaw=1500), t + 4000) == lib.ARM_EVT_NONE


@pytest.mark.parametrize(("kw", "reason"), [
    ({"calibrating": True}, "ARM_REFUSED_CALIBRATING"),
    ({"sensor_ok": False}, "ARM_REFUSED_SENSOR"),
    ({"failsafe": True}, "ARM_REFUSED_FAILSAFE"),
    ({"battery_low": True}, "ARM_REFUSED_BATTERY"),
])
def test_gesture_refusals(kw, reason):
    a = new_arm()
    _, e2, _ = gesture(a, **kw)
    assert e2 == lib.ARM_EVT_REFUSED
    assert a.last_refusal == getattr(lib, reason)
    assert not lib.arm_is_armed(a) and a.refusals == 1


def test_stale_rc_never_completes_a_gesture():
    a = new_arm()
    _, t = hold(a, 1.1, yaw=1000)
    assert lib.arm_update(a, inputs(yaw=1500, rc_ok=False), t) == lib.ARM_EVT_NONE
    assert a.state == lib.ARM_DISARMED


def test_request_runs_same_checks():
    a = new_arm()
    assert lib.arm_request(a, True, 0.0, inputs(thr=1500), 0) == lib.ARM_REFUSED_THROTTLE
    assert lib.arm_request(a, True, 0.0, inputs(calibrating=True), 0) == \
        lib.ARM_REFUSED_CALIBRATING
    assert lib.arm_request(a, True, 0.0, inputs(sensor_ok=False), 0) == lib.ARM_REFUSED_SENSOR
    assert lib.arm_request(a, True, 0.0, inputs(battery_low=True), 0) == lib.ARM_REFUSED_BATTERY
    # No receiver: refused too (the receiver failsafe would otherwise start its landing).
    assert lib.arm_request(a, True, 0.0, inputs(rc_ok=False), 0) == lib.ARM_REFUSED_RC
    assert not lib.arm_is_armed(a)
    assert lib.arm_request(a, True, 0.0, inputs(), 0) == lib.ARM_OK
    assert lib.arm_is_armed(a)
    assert lib.arm_request(a, False, 0.0, inputs(), 0) == lib.ARM_OK
    assert not lib.arm_is_armed(a)


def test_ground_station_disarm_in_flight_needs_landed_or_the_force_code():
    a = new_arm()
    lib.arm_request(a, True, 0.0, inputs(), 0)
    for p2 in (0.0, 1.0, 21195.0, 21197.0):
        assert lib.arm_request(a, False, p2, inputs(landed=False), 0) == lib.ARM_REFUSED_FLYING
        assert lib.arm_is_armed(a)
    assert lib.arm_request(a, False, FORCE, inputs(landed=False), 0) == lib.ARM_OK
    assert not lib.arm_is_armed(a)
    lib.arm_request(a, True, 0.0, inputs(), 0)
    assert lib.arm_request(a, False, 0.0, inputs(landed=True), 0) == lib.ARM_OK


def test_safety_cut_is_unconditional():
    a = new_arm()
    lib.arm_request(a, True, 0.0, inputs(), 0)
    lib.arm_disarm(a)
    assert not lib.arm_is_armed(a)


# ---- failsafe phases ----

def fs_cfg(guard=1.0, idle=0.3):
    c = ffi.new("fs_config_t *")
    c.guard_s, c.idle_s, c.land_rate, c.vz_p, c.vz_i = guard, idle, 0.5, 200.0, 100.0
    c.probe_every, c.probe_depth, c.probe_resp, c.sink_us = 0.5, 55.0, 0.5, 0.0
    c.inv_tau, c.thr_min, c.thr_max = 1.0 / 8.0, 1100.0, 1700.0
    return c


def fs_in(signal_ok=True, armed=True, bat_crit=False, landed=False, acc_up=0.0):
    i = ffi.new("fs_input_t *")
    i.signal_ok, i.armed, i.bat_crit, i.landed, i.acc_up = signal_ok, armed, bat_crit, landed, \
        acc_up
    return i


def new_fs():
    f = ffi.new("fs_t *")
    lib.fs_init(f)
    return f


def test_failsafe_short_dropout_recovers():
    f, c = new_fs(), fs_cfg()
    assert lib.fs_update(f, fs_in(), 0, c) == lib.FS_IDLE
    assert lib.fs_update(f, fs_in(signal_ok=False), 100_000, c) == lib.FS_GUARD
    assert f.cause == lib.FS_CAUSE_RX
    assert lib.fs_update(f, fs_in(), 500_000, c) == lib.FS_IDLE
    assert f.events == 1


def test_failsafe_guard_landing_touchdown_landed_then_recovery_hold():
    f, c = new_fs(), fs_cfg()
    lib.fs_update(f, fs_in(), 0, c)
    lib.fs_update(f, fs_in(signal_ok=False), 1000, c)
    assert lib.fs_update(f, fs_in(signal_ok=False), 1_001_000, c) == lib.FS_LANDING
    assert lib.fs_owns_throttle(f)
    # The signal coming back mid-descent does not hand control back.
    assert lib.fs_update(f, fs_in(), 2_000_000, c) == lib.FS_LANDING
    # The land detector confirms: idle, then off.
    assert lib.fs_update(f, fs_in(landed=True), 5_000_000, c) == lib.FS_TOUCHDOWN
    assert f.throttle_us == 1000.0
    assert lib.fs_update(f, fs_in(landed=True), 5_200_000, c) == lib.FS_TOUCHDOWN
    assert lib.fs_update(f, fs_in(landed=True), 5_300_000, c) == lib.FS_LANDED
    assert lib.fs_blocks_arming(f, 5_300_000)
    # Disarmed (the core cuts at LANDED); the signal has been back > 1 s: arming allowed again.
    assert lib.fs_update(f, fs_in(armed=False), 5_400_000, c) == lib.FS_IDLE
    assert not lib.fs_blocks_arming(f, 5_400_000)


def test_failsafe_needs_a_second_of_signal_before_rearming():
    f, c = new_fs(), fs_cfg(guard=0.0)
    lib.fs_update(f, fs_in(signal_ok=False), 0, c)
    lib.fs_update(f, fs_in(signal_ok=False, armed=False), 4000, c)
    assert f.phase == lib.FS_LANDED
    lib.fs_update(f, fs_in(armed=False), 100_000, c)
    assert lib.fs_update(f, fs_in(armed=False), 600_000, c) == lib.FS_LANDED
    assert lib.fs_update(f, fs_in(armed=False), 1_200_000, c) == lib.FS_IDLE


def test_failsafe_not_engaged_while_disarmed():
    f, c = new_fs(), fs_cfg()
    assert lib.fs_update(f, fs_in(signal_ok=False, armed=False), 0, c) == lib.FS_IDLE
    assert lib.fs_update(f, fs_in(armed=False, bat_crit=True), 0, c) == lib.FS_IDLE


def test_receiver_loss_on_the_ground_goes_straight_to_touchdown():
    f, c = new_fs(), fs_cfg()
    lib.fs_update(f, fs_in(signal_ok=False, landed=True), 0, c)
    assert lib.fs_update(f, fs_in(signal_ok=False, landed=True), 4000, c) == lib.FS_TOUCHDOWN


def test_critical_battery_lands_without_guard_and_stays_until_disarmed():
    f, c = new_fs(), fs_cfg()
    assert lib.fs_update(f, fs_in(bat_crit=True), 0, c) == lib.FS_LANDING
    assert f.cause == lib.FS_CAUSE_BATTERY
    assert lib.fs_update(f, fs_in(), 1_000_000, c) == lib.FS_LANDING
    lib.fs_update(f, fs_in(landed=True), 2_000_000, c)
    lib.fs_update(f, fs_in(landed=True), 2_400_000, c)
    assert f.phase == lib.FS_LANDED
    # A battery landing does not wait for a receiver recovery.
    assert lib.fs_update(f, fs_in(armed=False), 2_404_000, c) == lib.FS_IDLE


def test_falling_at_idle_after_a_false_touchdown_lands_again():
    f, c = new_fs(), fs_cfg()
    lib.fs_update(f, fs_in(bat_crit=True), 0, c)
    lib.fs_update(f, fs_in(landed=True), 100_000, c)
    assert f.phase == lib.FS_TOUCHDOWN
    assert lib.fs_update(f, fs_in(acc_up=-3.0), 150_000, c) == lib.FS_LANDING
