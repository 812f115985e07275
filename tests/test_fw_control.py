"""PID, mixer and battery compensation as plain functions.

The PID runs in fixed point (flight/pid.h): rates in rad/s Q20 in, a pulse in us Q8 out; these
helpers convert at the boundary so the tests speak in rad/s and us."""

from __future__ import annotations

import math

import pytest

from megafc._fc import ffi, lib


def gains(kp=1.0, ki=0.0, kd=0.0, i_limit=100.0, out_limit=400.0):
    g = ffi.new("pid_gains_t *")
    g.kp, g.ki, g.kd, g.i_limit, g.out_limit = kp, ki, kd, i_limit, out_limit
    return g


def coeffs(g, dt=0.004, lpf=0.0):
    c = ffi.new("pid_coeffs_t *")
    assert lib.pid_coeffs(c, g, dt, lpf)
    return c


RATE_ONE = 1 << lib.PID_RATE_Q
OUT_ONE = 1 << lib.PID_OUT_Q
INT_ONE = 1 << lib.PID_INT_Q


def rate_q(v):
    return round(v * RATE_ONE)


def upd(s, g, sp, meas, dt=0.004, lpf=0.0):
    return lib.pid_update(s, coeffs(g, dt, lpf), rate_q(sp), rate_q(meas)) / OUT_ONE


def new_pid():
    s = ffi.new("pid_state_t *")
    lib.pid_reset(s)
    return s


def test_pid_proportional_sign():
    s = new_pid()
    assert upd(s, gains(kp=2.0), 10.0, 4.0) == pytest.approx(12.0)
    assert upd(s, gains(kp=2.0), 4.0, 10.0) == pytest.approx(-12.0)


def test_pid_integral_clamped_and_reset():
    s, g = new_pid(), gains(kp=0.0, ki=50.0, i_limit=20.0)
    for _ in range(1000):
        out = upd(s, g, 10.0, 0.0)
    assert out == pytest.approx(20.0)
    lib.pid_reset(s)
    assert s.integ == 0
    assert upd(s, g, 0.0, 0.0) == 0.0


def test_pid_output_clamp_and_no_windup():
    s, g = new_pid(), gains(kp=100.0, ki=10.0, i_limit=1000.0, out_limit=50.0)
    for _ in range(500):
        out = upd(s, g, 10.0, 0.0)
    assert out == pytest.approx(50.0)
    # Saturated the whole time: the integrator did not grow behind the clamp.
    assert s.integ / INT_ONE < 1.0


def test_pid_derivative_on_measurement_no_setpoint_kick():
    s, g = new_pid(), gains(kp=0.0, kd=1.0)
    upd(s, g, 0.0, 0.0)
    assert upd(s, g, 100.0, 0.0) == 0.0  # setpoint step: no kick
    assert upd(s, g, 100.0, 1.0) == pytest.approx(-250.0)  # measurement moves


def test_pid_derivative_filter_first_order():
    """A ramp in the measurement: the filtered derivative approaches it as 1 - exp(-t/RC)."""
    s, g = new_pid(), gains(kp=0.0, kd=1.0)
    hz, dt = 20.0, 0.004
    out = 0.0
    for k in range(26):  # the first update only primes the derivative
        out = upd(s, g, 0.0, k * 0.004, dt, hz)  # measurement rising 1 unit/s
    rc = 1 / (2 * math.pi * hz)
    assert out == pytest.approx(-(1 - math.exp(-25 * dt / rc)), rel=0.02)


def test_pid_rejects_bad_samples():
    # A float setpoint reaches the PID only through pid_rate_q, which refuses what is not a
    # finite rate (the loop then holds the controller instead of feeding it).
    q = ffi.new("int32_t *")
    for bad in (math.nan, math.inf, -math.inf, 600.0):
        assert not lib.pid_rate_q(bad, q)
    assert lib.pid_rate_q(1.5, q) and q[0] == rate_q(1.5)
    s, g = new_pid(), gains(kp=1.0, ki=1.0)
    upd(s, g, 1.0, 0.0)
    assert s.integ > 0
    c = ffi.new("pid_coeffs_t *")
    assert not lib.pid_coeffs(c, g, 0.0, 0.0) and not lib.pid_coeffs(c, g, -1.0, 0.0)


def test_pid_matches_the_float_reference():
    """Random gains, filters and rate histories: the fixed-point PID follows the float form it
    replaced (parallel PID, derivative on the measurement through dt / (RC + dt), clamps,
    anti-windup) to within 0.02 us plus 0.1 % of the output, with the coefficients it was given
    (each within half a unit of its int16 format)."""
    import random

    rnd = random.Random(3)
    for n in range(60):
        kp, ki, kd = rnd.uniform(0, 300), rnd.uniform(0, 2000), rnd.uniform(0, 5)
        if n >= 40:  # up to the parameters' ends: 20 us per deg/s, 200 us per deg, 2 us per deg/s^2
            kp, ki, kd = rnd.uniform(0, 1146), rnd.uniform(0, 11459), rnd.uniform(0, 114.6)
        i_lim, o_lim, lpf = rnd.uniform(20, 300), rnd.uniform(100, 500), rnd.choice([0, 60])
        dt = 0.004
        c = coeffs(gains(kp, ki, kd, i_lim, o_lim), dt, lpf)
        s = new_pid()
        alpha = 1.0 if lpf <= 0 else (lambda w: w / (1 + w))(2 * math.pi * lpf * dt)
        # the int16 coefficients, each rounded to its format
        for want_c, got_c, q in ((kp, c.kp, lib.PID_KP_Q),
                                 (ki * dt, c.ki_dt, lib.PID_KI_Q - c.ki_sh),
                                 (kd / dt, c.kd_inv_dt, lib.PID_KD_Q - c.kd_sh)):
            assert abs(got_c / 2**q - want_c) <= 0.5 / 2**q
        if lpf > 0:
            assert abs(c.d_alpha / 2**lib.PID_ALPHA_Q - alpha) <= 0.5 / 2**lib.PID_ALPHA_Q
            alpha = c.d_alpha / 2**lib.PID_ALPHA_Q
        kp, ki = c.kp / 2**lib.PID_KP_Q, c.ki_dt / 2 ** (lib.PID_KI_Q - c.ki_sh) / dt
        kd = c.kd_inv_dt / 2 ** (lib.PID_KD_Q - c.kd_sh) * dt
        integ = d_filt = 0.0
        prev = None
        meas = 0.0
        for _ in range(200):
            sp = rnd.uniform(-2, 2)
            meas += rnd.uniform(-0.05, 0.05)
            got = lib.pid_update(s, c, rate_q(sp), rate_q(meas)) / OUT_ONE
            err = sp - meas
            delta = 0.0 if prev is None else prev - meas
            prev = meas
            d_filt += alpha * (delta - d_filt)
            di = ki * dt * err
            integ = max(-i_lim, min(i_lim, integ + di))
            out = kp * err + integ + kd / dt * d_filt
            want = max(-o_lim, min(o_lim, out))
            if abs(out) > o_lim and (out < 0) == (err < 0):
                integ = max(-i_lim, min(i_lim, integ - di))
            assert got == pytest.approx(want, abs=0.02 + 1e-3 * abs(want))
            integ = s.integ / INT_ONE  # the references stay in step (rounding does not drift)


def mix(frame, thr, r, p, y):
    out = ffi.new("float[4]")
    lib.mix_apply(frame, thr, r, p, y, out)
    return list(out)


# conventions.md: X = M1 FR CCW, M2 RR CW, M3 RL CCW, M4 FL CW; '+' = M1 F CW, M2 R CCW,
# M3 B CW, M4 L CCW. Positive roll = right down (left motors up), pitch = nose up (front up),
# yaw = nose right (CCW props up).
@pytest.mark.parametrize(("frame", "axis", "expect"), [
    (0, "roll", [-1, -1, 1, 1]),
    (0, "pitch", [1, -1, -1, 1]),
    (0, "yaw", [1, -1, 1, -1]),
    (1, "roll", [0, -1, 0, 1]),
    (1, "pitch", [1, 0, -1, 0]),
    (1, "yaw", [-1, 1, -1, 1]),
])
def test_mixer_signs(frame, axis, expect):
    cmd = {"roll": (10, 0, 0), "pitch": (0, 10, 0), "yaw": (0, 0, 10)}[axis]
    out = mix(frame, 1500.0, *cmd)
    assert [round((o - 1500) / 10) for o in out] == expect


def test_mixer_limit_keeps_differential():
    out = ffi.new("float[4]", [1850, 1750, 1650, 1750])
    lib.mix_limit(out, 1100.0, 1800.0)
    assert list(out) == [1800, 1700, 1600, 1700]
    out = ffi.new("float[4]", [1000, 1200, 1900, 1300])
    lib.mix_limit(out, 1100.0, 1800.0)
    assert list(out) == [1100, 1100, 1800, 1200]


def _mix_q(frame, thr, r, p, y, lo, hi):
    out = ffi.new("int32_t[4]")
    q = lib.MIX_Q_ONE
    lib.mix_apply_q(frame, int(thr * q), int(r * q), int(p * q), int(y * q), out)
    lib.mix_limit_q(out, int(lo * q), int(hi * q))
    return [v / q for v in out]


@pytest.mark.parametrize("frame", [0, 1])
def test_integer_mixer_matches_the_float_one(frame):
    # The loop flies the 1/16 us integer path; it must give the float mixer's pulses.
    import random

    rnd = random.Random(7)
    for _ in range(300):
        thr = rnd.uniform(1000, 1900)
        r, p, y = (rnd.uniform(-400, 400) for _ in range(3))
        ref = ffi.new("float[4]")
        lib.mix_apply(frame, thr, r, p, y, ref)
        lib.mix_limit(ref, 1100.0, 1800.0)
        got = _mix_q(frame, thr, r, p, y, 1100.0, 1800.0)
        for a, b in zip(got, ref, strict=True):
            assert abs(a - b) <= 4.0 / lib.MIX_Q_ONE  # four truncated 1/16 us terms at most


def test_integer_battery_compensation_matches_the_float_one():
    q = lib.MIX_Q_ONE
    for gain in (1.0, 1.07, 1.24, 1.5, 2.0, math.nan):
        gq = lib.bat_comp_gain_q14(gain)
        g = min(gain, 1.5) if gain >= 1.0 else 1.0
        assert gq == round(g * lib.BAT_GAIN_Q14_ONE)
        for pulse in (1000.0, 1100.0, 1100.5, 1500.0, 1800.0):
            ref = lib.bat_compensate(pulse, 1100.0, g)
            got = lib.bat_compensate_q(int(pulse * q), 1100 * q, gq) / q
            assert got == pytest.approx(ref, abs=1.0 / q)
