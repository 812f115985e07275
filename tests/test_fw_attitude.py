"""Complementary filter: convergence, dt, gates, Euler kinematics."""

from __future__ import annotations

import math

import pytest

from megafc._fc import ffi, lib

G = 9.80665


def cfg(tau=1.0, win=0.15, tilt_deg=90.0):
    c = ffi.new("att_config_t *")
    c.tau, c.acc_window, c.cos_tilt_max = tau, win, math.cos(math.radians(tilt_deg))
    return c


def new_att():
    a = ffi.new("att_t *")
    lib.att_init(a)
    return a


def accel_for(roll, pitch):
    """Specific force at rest for a ZYX attitude (conventions.md)."""
    return ffi.new("float[3]", [G * math.sin(pitch), -G * math.sin(roll) * math.cos(pitch),
                                -G * math.cos(roll) * math.cos(pitch)])


def test_reset_from_accel_signs():
    a = new_att()
    lib.att_reset_from_accel(a, accel_for(math.radians(20), math.radians(-10)))
    assert math.degrees(a.roll) == pytest.approx(20, abs=1e-3)
    assert math.degrees(a.pitch) == pytest.approx(-10, abs=1e-3)


def test_converges_to_accel_with_time_constant():
    a = new_att()
    gyro = ffi.new("float[3]", [0, 0, 0])
    acc = accel_for(math.radians(10), 0.0)
    for _ in range(250):  # 1 s = one time constant
        lib.att_update(a, gyro, acc, 0.004, cfg(tau=1.0))
    assert math.degrees(a.roll) == pytest.approx(10 * (1 - math.exp(-1)), abs=0.1)
    for _ in range(250 * 6):
        lib.att_update(a, gyro, acc, 0.004, cfg(tau=1.0))
    assert math.degrees(a.roll) == pytest.approx(10, abs=0.02)


def test_dt_is_honoured():
    """The same rate integrated with a different tick gives the same angle."""
    for dt, n in ((0.004, 250), (0.002, 500), (0.010, 100)):
        a = new_att()
        gyro = ffi.new("float[3]", [math.radians(30), 0, 0])
        for _ in range(n):
            lib.att_update(a, gyro, accel_for(0, 0), dt, cfg(tau=1e9))
        assert math.degrees(a.roll) == pytest.approx(30, abs=0.05)


def test_accel_rejected_outside_one_g_window_and_tilt_gate():
    a = new_att()
    gyro = ffi.new("float[3]", [0, 0, 0])
    acc = accel_for(math.radians(10), 0)
    big = ffi.new("float[3]", [x * 1.5 for x in acc])
    for _ in range(500):
        lib.att_update(a, gyro, big, 0.004, cfg(tau=0.5))
    assert a.roll == 0.0 and not a.acc_used and a.acc_rejected == 500
    # Estimate tilted beyond the gate: the accelerometer (reading "level") is not trusted.
    a2 = new_att()
    a2.roll = math.radians(10)
    for _ in range(500):
        lib.att_update(a2, gyro, accel_for(0, 0), 0.004, cfg(tau=0.5, tilt_deg=5))
    assert math.degrees(a2.roll) == pytest.approx(10, abs=1e-4)


def test_yaw_coupling_through_euler_rates():
    """Pitched up 30 deg, a body yaw rate r moves heading by r/cos(theta) and roll by
    r tan(theta) (the coupling the thesis sketch approximates with sin(yaw*dt) terms)."""
    a = new_att()
    a.pitch = math.radians(30)
    r, dt = math.radians(10), 0.004
    lib.att_update(a, ffi.new("float[3]", [0, 0, r]), accel_for(0, 0), dt, cfg(tau=1e9))
    assert a.yaw == pytest.approx(r / math.cos(math.radians(30)) * dt, rel=1e-4)
    assert a.roll == pytest.approx(r * math.tan(math.radians(30)) * dt, rel=1e-4)
    # Rolled 90 deg, a body yaw rate is a nose-down pitch rate: theta' = -r sin(phi).
    b = new_att()
    b.roll = math.radians(90)
    lib.att_update(b, ffi.new("float[3]", [0, 0, r]), accel_for(0, 0), dt, cfg(tau=1e9))
    assert b.pitch == pytest.approx(-r * dt, rel=1e-4)


def test_nan_gyro_and_zero_dt_ignored():
    a = new_att()
    a.roll = 0.1
    lib.att_update(a, ffi.new("float[3]", [math.nan, 0, 0]), accel_for(0, 0), 0.004, cfg())
    lib.att_update(a, ffi.new("float[3]", [1, 0, 0]), accel_for(0, 0), 0.0, cfg())
    assert a.roll == pytest.approx(0.1)


def _wrap(x):
    return (x + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_correction_matches_the_atan2_formula(seed):
    """The correction step is the textbook one, roll += k * wrap(atan2(-ay, -az) - roll),
    pitch += k * (atan2(ax, hypot(ay, az)) - pitch), k = dt / (tau + dt), for small and large
    errors and an estimate moved since the last propagation (a reference for any cheaper form
    of the correction)."""
    import random

    rnd = random.Random(seed)
    gyro = ffi.new("float[3]")
    for _ in range(200):
        a = new_att()
        a.roll, a.pitch = rnd.uniform(-0.5, 0.5), rnd.uniform(-0.5, 0.5)
        gyro[0], gyro[1], gyro[2] = (rnd.uniform(-3, 3) for _ in range(3))
        lib.att_propagate(a, gyro, 0.004)
        a.roll += rnd.uniform(-0.05, 0.05)  # moved since (a reset, a second propagation)
        big = rnd.random() < 0.3
        span = 1.2 if big else 0.15
        acc = accel_for(a.roll + rnd.uniform(-span, span), a.pitch + rnd.uniform(-span, span))
        roll0, pitch0 = a.roll, a.pitch
        k = 0.02 / (1.0 + 0.02)
        want_roll = _wrap(roll0 + k * _wrap(math.atan2(-acc[1], -acc[2]) - roll0))
        want_pitch = pitch0 + k * (math.atan2(acc[0], math.hypot(acc[1], acc[2])) - pitch0)
        lib.att_correct(a, acc, 0.02, cfg(tau=1.0, tilt_deg=90.0))
        assert a.acc_used
        assert a.roll == pytest.approx(want_roll, abs=2e-6)
        assert a.pitch == pytest.approx(want_pitch, abs=2e-6)
