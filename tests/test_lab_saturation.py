"""Saturation: the setpoint map past THR_MAX, and the LQG's disturbance estimate while the thrust
is clipped (anti-windup)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from megafc.lab.controllers.base import State, ThrustModel, setpoint_from_accel
from megafc.lab.controllers.lqr import Lqg
from megafc.lab.trajectory import Ref
from megafc.plant import get_preset

MODEL = ThrustModel.of(get_preset("thesis"))


def test_past_thr_max_the_vertical_keeps_priority() -> None:
    g = MODEL.gravity
    t_max = MODEL.max_thrust() / MODEL.mass  # m/s^2 of thrust at THR_MAX
    # a climb that with this sideways demand needs more than THR_MAX gives
    sp = setpoint_from_accel(np.array([8.0, 0.0, -9.5]), 0.0, MODEL)
    assert sp.saturated and sp.thrust == pytest.approx(MODEL.max_fraction)
    a = np.array(sp.accel)
    assert a[2] == pytest.approx(-9.5)  # the vertical demand is kept ...
    assert 0.0 < a[0] < 6.0  # ... and the sideways one shortened
    # the acceleration it reports is the one the clipped thrust gives
    assert np.linalg.norm(a - np.array([0.0, 0.0, g])) == pytest.approx(t_max)
    assert math.tan(abs(sp.pitch)) == pytest.approx(a[0] / (g - a[2]))  # and the attitude
    # more than THR_MAX straight up: all of it vertical
    sp = setpoint_from_accel(np.array([3.0, 1.0, -30.0]), 0.0, MODEL)
    assert sp.accel[0] == 0.0 and sp.accel[1] == 0.0
    assert sp.accel[2] == pytest.approx(g - t_max)
    # within the limits nothing is clipped and the acceleration comes back as asked
    sp = setpoint_from_accel(np.array([1.0, -0.5, -2.0]), 0.3, MODEL)
    assert not sp.saturated and np.allclose(sp.accel, (1.0, -0.5, -2.0))


def _stuck_climb(hold_s: float) -> tuple[float, bool]:
    """An LQG asked to climb far faster than THR_MAX allows, with a vehicle that does not
    move at all (as the thrust map's promise fails at its top); returns the vertical
    disturbance it ends up believing and whether its thrust was clipped."""
    ctrl = Lqg(MODEL, hold_s=hold_s)
    p0 = np.array([0.0, 0.0, -3.0])  # airborne (the estimator learns nothing on the ground)
    sp = None
    for k in range(100):  # 1 s at 100 Hz; positions 10 ms late, as mocap gives them
        t = 1.0 + 0.01 * k
        st = State(t, p0.copy(), np.zeros(3), p_meas=p0.copy(), t_meas=t - 0.01)
        ref = Ref(p0 + np.array([0.0, 0.0, -1.0]), np.zeros(3), np.array([0.0, 0.0, -30.0]))
        sp = ctrl.update(st, ref, 0.01)
        ctrl.ground_z = 0.0  # took off from z = 0 (the first fix sets it; this one is aloft)
    assert ctrl.x is not None and sp is not None
    return float(ctrl.x[2, 2]), ctrl.thrust_clipped


def test_lqg_holds_its_disturbance_while_the_thrust_is_clipped() -> None:
    d_held, clipped = _stuck_climb(hold_s=0.15)
    assert clipped
    assert abs(d_held) < 0.5
    # without the hold the shortfall is learned as a downward "wind" of metres per second
    # squared (the windup the hold prevents; also shows this test can fail)
    d_free, _ = _stuck_climb(hold_s=-1.0)
    assert d_free > 3.0
