"""Complementary filter: convergence, dt, gates, Euler kinematics.

The propagation runs in fixed point (flight/attitude.h): rates in rad/s Q20, dt in us; these
helpers convert at the boundary so the tests speak in rad/s and seconds."""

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


def rates(*w):
    return ffi.new("int32_t[3]", [round(x * (1 << lib.ATT_RATE_Q)) for x in w])


def us(dt):
    return round(dt * 1e6)


def accel_for(roll, pitch):
    """Specific force at rest for a ZYX attitude (conventions.md), m/s^2."""
    return [G * math.sin(pitch), -G * math.sin(roll) * math.cos(pitch),
            -G * math.cos(roll) * math.cos(pitch)]


def acc_q(acc):
    """m/s^2 -> the filter's g Q26."""
    return ffi.new("int32_t[3]", [round(x / G * (1 << lib.ATT_ACC_Q)) for x in acc])


def test_reset_from_accel_signs():
    a = new_att()
    lib.att_reset_from_accel(a, ffi.new("float[3]", accel_for(math.radians(20), math.radians(-10))))
    assert math.degrees(a.roll) == pytest.approx(20, abs=1e-3)
    assert math.degrees(a.pitch) == pytest.approx(-10, abs=1e-3)


def test_converges_to_accel_with_time_constant():
    a = new_att()
    gyro = rates(0, 0, 0)
    acc = acc_q(accel_for(math.radians(10), 0.0))
    for _ in range(250):  # 1 s = one time constant
        lib.att_update(a, gyro, acc, 4000, cfg(tau=1.0))
    assert math.degrees(a.roll) == pytest.approx(10 * (1 - math.exp(-1)), abs=0.1)
    for _ in range(250 * 6):
        lib.att_update(a, gyro, acc, 4000, cfg(tau=1.0))
    assert math.degrees(a.roll) == pytest.approx(10, abs=0.02)


def test_dt_is_honoured():
    """The same rate integrated with a different tick gives the same angle."""
    for dt, n in ((0.004, 250), (0.002, 500), (0.010, 100)):
        a = new_att()
        gyro = rates(math.radians(30), 0, 0)
        for _ in range(n):
            lib.att_update(a, gyro, acc_q(accel_for(0, 0)), us(dt), cfg(tau=1e9))
        assert math.degrees(a.roll) == pytest.approx(30, abs=0.05)


def test_accel_rejected_outside_one_g_window_and_tilt_gate():
    a = new_att()
    gyro = rates(0, 0, 0)
    acc = accel_for(math.radians(10), 0)
    big = acc_q([x * 1.5 for x in acc])
    for _ in range(500):
        lib.att_update(a, gyro, big, 4000, cfg(tau=0.5))
    assert a.roll == 0.0 and not a.acc_used and a.acc_rejected == 500
    # Estimate tilted beyond the gate: the accelerometer (reading "level") is not trusted.
    a2 = new_att()
    lib.att_set(a2, math.radians(10), 0.0, 0.0)
    lib.att_propagate(a2, gyro, 4000)  # the tilt gate looks at the last propagation
    for _ in range(500):
        lib.att_update(a2, gyro, acc_q(accel_for(0, 0)), 4000, cfg(tau=0.5, tilt_deg=5))
    assert math.degrees(a2.roll) == pytest.approx(10, abs=1e-4)


def test_yaw_coupling_through_euler_rates():
    """Pitched up 30 deg, a body yaw rate r moves heading by r/cos(theta) and roll by
    r tan(theta) (the coupling the thesis sketch approximates with sin(yaw*dt) terms)."""
    a = new_att()
    lib.att_set(a, 0.0, math.radians(30), 0.0)
    r, dt = math.radians(10), 0.004
    lib.att_update(a, rates(0, 0, r), acc_q(accel_for(0, 0)), us(dt), cfg(tau=1e9))
    assert a.yaw == pytest.approx(r / math.cos(math.radians(30)) * dt, rel=1e-4)
    assert a.roll == pytest.approx(r * math.tan(math.radians(30)) * dt, rel=1e-4)
    # Rolled 90 deg, a body yaw rate is a nose-down pitch rate: theta' = -r sin(phi).
    b = new_att()
    lib.att_set(b, math.radians(90), 0.0, 0.0)
    lib.att_update(b, rates(0, 0, r), acc_q(accel_for(0, 0)), us(dt), cfg(tau=1e9))
    assert b.pitch == pytest.approx(-r * dt, rel=1e-4)


def test_zero_dt_ignored():
    # (NaN rates cannot reach the filter: they are integer counts scaled in integers)
    a = new_att()
    lib.att_set(a, 0.1, 0.0, 0.0)
    lib.att_update(a, rates(1, 0, 0), acc_q(accel_for(0, 0)), 0, cfg())
    lib.att_propagate(a, rates(1, 0, 0), 0)
    assert a.roll == pytest.approx(0.1)


@pytest.mark.parametrize("seed", [4, 5])
def test_fixed_point_propagation_matches_the_euler_kinematics(seed):
    """Random attitudes within +-1 rad and rates up to 8 rad/s (the gyro's end): one step of the
    integer propagation against the ZYX Euler-rate relation in double precision, within 2e-4 of
    the rate terms' size (|p| + |q| + |r|) dt / cos(pitch) plus 4e-8 rad; and 2,500 steps (10 s)
    of a constant rotation against the same relation integrated in double, within 2e-4 rad."""
    import random

    rnd = random.Random(seed)
    for _ in range(300):
        roll, pitch, yaw = rnd.uniform(-0.99, 0.99), rnd.uniform(-0.99, 0.99), rnd.uniform(-3, 3)
        w = [rnd.uniform(-8, 8) for _ in range(3)]
        dt = rnd.choice([0.004, 0.004, 0.002, 0.010, 0.05])
        a = new_att()
        lib.att_set(a, roll, pitch, yaw)
        lib.att_propagate(a, rates(*w), us(dt))
        sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
        qr = w[1] * sr + w[2] * cr
        want = (roll + (w[0] + qr * sp / cp) * dt, pitch + (w[1] * cr - w[2] * sr) * dt,
                _wrap(yaw + qr / cp * dt))
        # Q15 sin/cos, Q14 1/cos: ~3e-5 of each rate term, whatever the terms cancel to
        scale = sum(abs(x) for x in w) * dt / cp
        for got, exp in zip((a.roll, a.pitch, a.yaw), want, strict=True):
            assert abs(_wrap(got - exp)) <= 2e-4 * scale + 4e-8
    for _ in range(3):
        w = [rnd.uniform(-0.3, 0.3) for _ in range(3)]
        a = new_att()
        r = p = y = 0.0
        for _ in range(2500):
            sr, cr, sp, cp = math.sin(r), math.cos(r), math.sin(p), math.cos(p)
            qr = w[1] * sr + w[2] * cr
            r, p, y = (r + (w[0] + qr * sp / cp) * 0.004, p + (w[1] * cr - w[2] * sr) * 0.004,
                       _wrap(y + qr / cp * 0.004))
            r = _wrap(r)
            lib.att_propagate(a, rates(*w), 4000)
        assert abs(_wrap(a.roll - r)) < 2e-4 and abs(a.pitch - p) < 2e-4
        assert abs(_wrap(a.yaw - y)) < 2e-4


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
    for _ in range(200):
        a = new_att()
        lib.att_set(a, rnd.uniform(-0.5, 0.5), rnd.uniform(-0.5, 0.5), 0.0)
        lib.att_propagate(a, rates(*(rnd.uniform(-3, 3) for _ in range(3))), 4000)
        # moved since (a reset, a second propagation)
        lib.att_set(a, a.roll + rnd.uniform(-0.05, 0.05), a.pitch, a.yaw)
        big = rnd.random() < 0.3
        span = 1.2 if big else 0.15
        acc = accel_for(a.roll + rnd.uniform(-span, span), a.pitch + rnd.uniform(-span, span))
        roll0, pitch0 = a.roll, a.pitch
        k = 0.02 / (1.0 + 0.02)
        want_roll = _wrap(roll0 + k * _wrap(math.atan2(-acc[1], -acc[2]) - roll0))
        want_pitch = pitch0 + k * (math.atan2(acc[0], math.hypot(acc[1], acc[2])) - pitch0)
        lib.att_correct(a, acc_q(acc), 20000, cfg(tau=1.0, tilt_deg=90.0))
        assert a.acc_used
        assert a.roll == pytest.approx(want_roll, abs=2e-6)
        assert a.pitch == pytest.approx(want_pitch, abs=2e-6)


def test_integer_accelerometer_scaling_matches_the_float_one():
    """acal_apply_q (g Q26, what the correction takes) and acal_apply (its m/s^2 copy) against
    the float calibration (counts * sign * scale / 4096 - (offset * scale + trim)) for random
    calibrations and counts: within 1e-5 g."""
    import random

    rnd = random.Random(11)
    c = ffi.new("acal_coeffs_t *")
    counts = ffi.new("int16_t[3]")
    ms2, got = ffi.new("float[3]"), ffi.new("int32_t[3]")
    for _ in range(50):
        o = [rnd.uniform(-0.5, 0.5) for _ in range(3)]
        s = [rnd.uniform(0.8, 1.2) for _ in range(3)]
        t = [rnd.uniform(-0.3, 0.3) for _ in range(2)]
        ofs, scl, trim = ffi.new("float[3]", o), ffi.new("float[3]", s), ffi.new("float[2]", t)
        o, s, t = list(ofs), list(scl), [*trim, 0.0]  # as the firmware holds them
        lib.acal_coeffs(c, ofs, scl, trim)
        for _ in range(20):
            for i in range(3):
                counts[i] = rnd.randint(-32768, 32767)
            lib.acal_apply(c, counts, ms2)
            lib.acal_apply_q(c, counts, got)
            for i in range(3):
                sign = 1.0 if i == 0 else -1.0  # sensor FLU -> body FRD
                ref = counts[i] * sign * s[i] / 4096.0 - (o[i] * s[i] + t[i])
                assert got[i] / (1 << lib.ATT_ACC_Q) == pytest.approx(ref, abs=1e-5)
                assert ms2[i] / G == pytest.approx(ref, abs=1e-5)


def test_q15_sin_cos_within_a_unit_on_both_polynomials():
    """The propagation's sin and cos (Q15, kept in att_t): below 0.2 rad the short Taylor forms
    (x - x^3/6, 1 - x^2/2 + x^4/24), beyond them the fitted degree-7/6 ones, and at the switch
    itself: each within one unit of Q15 of the true value (1.25 on the fitted ones, whose Q30
    chain rounds a little more), and 1 - cos exactly 0 at 0."""
    import random

    rnd = random.Random(11)
    angles = [0.0, 0.2, -0.2, 0.2 - 1e-7, -0.2 + 1e-7, 0.99, -0.99, 1e-6, 0.99999, -0.99999]
    angles += [rnd.uniform(-0.25, 0.25) for _ in range(3000)]
    angles += [rnd.uniform(-0.999, 0.999) for _ in range(1000)]
    for x in angles:
        a = new_att()
        lib.att_set(a, x, x, 0.0)
        lib.att_propagate(a, rates(0, 0, 0), 4000)
        s, c = math.sin(a.roll), math.cos(a.roll)  # the angle as Q26 holds it
        tol = 1.0 if abs(x) < 0.2 else 1.25
        for got, want in ((a.sr_q, s), (a.sp_q, s), (a.cr_q, c), (a.cp_q, c)):
            assert abs(got - min(32767, want * 32768)) <= tol, (x, got, want * 32768)
    a = new_att()
    lib.att_propagate(a, rates(0, 0, math.radians(10)), 4000)
    assert a.cr_q == a.cp_q == 32767 and a.yaw == pytest.approx(math.radians(10) * 0.004, 1e-4)


@pytest.mark.parametrize("seed", [6, 7])
def test_propagation_beyond_one_radian_matches_the_euler_kinematics(seed):
    """Beyond 1 rad of roll or pitch (a flip, tumbling) the float form with the library's sin
    and cos: one step against the ZYX Euler-rate relation in double precision."""
    import random

    rnd = random.Random(seed)
    for _ in range(300):
        if rnd.random() < 0.5:
            roll, pitch = rnd.choice([-1, 1]) * rnd.uniform(1.0, 3.1), rnd.uniform(-1.3, 1.3)
        else:
            roll, pitch = rnd.uniform(-3.1, 3.1), rnd.choice([-1, 1]) * rnd.uniform(1.0, 1.4)
        yaw = rnd.uniform(-3, 3)
        w = [rnd.uniform(-8, 8) for _ in range(3)]
        a = new_att()
        lib.att_set(a, roll, pitch, yaw)
        roll, pitch, yaw = a.roll, a.pitch, a.yaw  # as float holds them
        lib.att_propagate(a, rates(*w), 4000)
        wq = [round(x * (1 << lib.ATT_RATE_Q)) / (1 << lib.ATT_RATE_Q) for x in w]
        sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
        qr = wq[1] * sr + wq[2] * cr
        dt = 0.004
        want = (_wrap(roll + (wq[0] + qr * sp / cp) * dt), pitch + (wq[1] * cr - wq[2] * sr) * dt,
                _wrap(yaw + qr / cp * dt))
        scale = sum(abs(x) for x in w) * dt / abs(cp)
        for got, exp in zip((a.roll, a.pitch, a.yaw), want, strict=True):
            assert abs(_wrap(got - exp)) <= 1e-5 * scale + 1e-6, (roll, pitch, got, exp)
