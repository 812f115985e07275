"""PID, mixer and battery compensation as plain functions."""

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


def upd(s, g, sp, meas, dt=0.004, lpf=0.0):
    return lib.pid_update(s, coeffs(g, dt, lpf), sp, meas)


def new_pid():
    s = ffi.new("pid_state_t *")
    lib.pid_reset(s)
    return s


def test_pid_proportional_sign():
    s = new_pid()
    assert upd(s, gains(kp=2.0), 10.0, 4.0) == pytest.approx(12.0)


def test_pid_integral_clamped_and_reset():
    s, g = new_pid(), gains(kp=0.0, ki=50.0, i_limit=20.0)
    for _ in range(1000):
        out = upd(s, g, 10.0, 0.0)
    assert out == pytest.approx(20.0)
    lib.pid_reset(s)
    assert s.integ == 0.0
    assert upd(s, g, 0.0, 0.0) == 0.0


def test_pid_output_clamp_and_no_windup():
    s, g = new_pid(), gains(kp=100.0, ki=10.0, i_limit=1000.0, out_limit=50.0)
    for _ in range(500):
        out = upd(s, g, 10.0, 0.0)
    assert out == pytest.approx(50.0)
    # Saturated the whole time: the integrator did not grow behind the clamp.
    assert s.integ < 1.0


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
    s, g = new_pid(), gains(kp=1.0, ki=1.0)
    upd(s, g, 1.0, 0.0)
    before = s.integ
    upd(s, g, 1.0, math.nan)
    assert s.integ == before
    c = ffi.new("pid_coeffs_t *")
    assert not lib.pid_coeffs(c, g, 0.0, 0.0) and not lib.pid_coeffs(c, g, -1.0, 0.0)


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
