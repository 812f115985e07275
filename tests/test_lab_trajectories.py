"""The lab's spline and landing trajectories: closed forms, obstacles, the fuzzy velocity, and a
landing flown on the moving pad."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from megafc.lab import trajectory as tr
from megafc.lab.runner import LabConfig, fly


def _num(f, t: float, h: float = 1e-5) -> np.ndarray:
    return (f(t + h) - f(t - h)) / (2 * h)


def test_quintic_is_the_thesis_minimum_jerk_polynomial() -> None:
    p0, v0, a0 = np.array([1.0, -2.0, -3.0]), np.array([0.5, 0.2, -0.1]), np.array([0.3, 0, 1])
    p1 = np.array([4.0, 1.0, 0.0])
    T = 5.0
    f = tr.quintic(p0, v0, a0, p1, np.zeros(3), np.zeros(3), T)
    # Thesis Eqs. 6.18-6.19 in normalised time r = t / T.
    c = [p0, T * v0, T * T * a0 / 2, 10 * (p1 - p0) - 6 * T * v0 - 3 * T * T * a0 / 2,
         -15 * (p1 - p0) + 8 * T * v0 + 3 * T * T * a0 / 2,
         6 * (p1 - p0) - 3 * T * v0 - T * T * a0 / 2]
    for t in (0.0, 1.3, 2.5, 4.9):
        r = t / T
        assert f(t).p == pytest.approx(sum(ck * r**k for k, ck in enumerate(c)), abs=1e-9)
    # Eq. 6.22: the jerk at t0
    assert f(0.0).j == pytest.approx(60 / T**3 * (p1 - p0) - 36 / T**2 * v0 - 9 / T * a0)


def test_quintic_meets_a_moving_final_state() -> None:
    v1, a1 = np.array([0.4, 0.3, 0.3]), np.array([0.0, 0.1, 0.0])
    f = tr.quintic(np.zeros(3), np.ones(3), np.zeros(3), np.array([3.0, 2.0, 0.0]), v1, a1, 4.0)
    end = f(4.0 - 1e-9)
    assert end.p == pytest.approx([3.0, 2.0, 0.0], abs=1e-6)
    assert end.v == pytest.approx(v1, abs=1e-6) and end.a == pytest.approx(a1, abs=1e-6)
    for t in (0.7, 2.2, 3.9):
        assert _num(lambda s: f(s).p, t) == pytest.approx(f(t).v, abs=1e-5)
        assert _num(lambda s: f(s).a, t) == pytest.approx(f(t).j, abs=1e-4)


def test_spline_passes_the_waypoints_smoothly_and_at_rest_at_the_ends() -> None:
    pts = [np.array(p) for p in ([0, 0, 0], [1, 2, -1], [3, 1, -2], [4, -1, -1.5])]
    times = [0.0, 2.0, 3.5, 6.0]
    f = tr.cubic_spline(pts, times)
    for p, t in zip(pts, times, strict=True):
        assert f(t).p == pytest.approx(p, abs=1e-12)
    assert f(0.0).v == pytest.approx(np.zeros(3)) and f(6.0).v == pytest.approx(np.zeros(3))
    for t in times[1:-1]:  # continuous velocity and acceleration across the knots
        assert f(t - 1e-7).v == pytest.approx(f(t + 1e-7).v, abs=1e-5)
        assert f(t - 1e-7).a == pytest.approx(f(t + 1e-7).a, abs=1e-4)
    for t in (0.5, 2.7, 5.1):
        assert _num(lambda s: f(s).p, t) == pytest.approx(f(t).v, abs=1e-6)
        assert _num(lambda s: f(s).v, t) == pytest.approx(f(t).a, abs=1e-5)


def test_spline_avoids_the_obstacles_a_straight_line_would_hit() -> None:
    s = tr.spline()
    path = [s.sample(t).p for t in np.linspace(0.0, s.duration, 4000)]
    for box in tr.SPLINE_OBSTACLES:
        assert min(box.distance(p) for p in path) >= 0.4, box
    a, b = path[0], path[-1]
    straight = [a + (b - a) * k for k in np.linspace(0, 1, 400)]
    assert any(min(box.distance(p) for p in straight) == 0.0 for box in tr.SPLINE_OBSTACLES)


def test_fuzzy_velocity_rules() -> None:
    assert tr.fuzzy_speed(5.0, 0.0) == pytest.approx(tr.FUZZY_V[2, 0])
    assert tr.fuzzy_speed(0.0, 1.5) == pytest.approx(tr.FUZZY_V[0, 2])
    speeds = [tr.fuzzy_speed(d, 0.5) for d in np.linspace(0.0, 6.0, 25)]
    assert all(b >= a for a, b in itertools.pairwise(speeds))  # farther: faster
    assert tr.fuzzy_speed(1.0, 0.2) < tr.fuzzy_speed(1.0, 1.2)


def test_landing_plan_arrives_on_the_moving_pad() -> None:
    land = tr.landing(np.random.default_rng(5))
    assert land.pad is not None
    refs = [(t, land.sample(t)) for t in np.arange(0.0, 20.0, 0.004)]
    touch = next((t, r) for t, r in refs if r.p[2] >= 0.0)  # the plan reaches the pad's surface
    t, r = touch
    assert np.linalg.norm(r.p[:2] - land.pad.position(t)[:2]) < 0.05
    assert r.v[:2] == pytest.approx(land.pad.velocity(t)[:2], abs=0.08)  # moving with it
    assert 0.1 < r.v[2] <= tr.TOUCH_SPEED + 0.05  # still descending, gently
    assert 5.0 < t < 15.0
    speeds = np.array([np.linalg.norm(r.v) for _, r in refs if _ < t])
    assert speeds.max() < 2.5


def test_landing_flight_touches_down_on_the_pad() -> None:
    rep, _ = fly(LabConfig("landing", "lqr", seed=3))
    land = rep["landing"]
    assert land["success"], land
    assert land["miss_m"] <= 0.10 and land["relative_speed_m_s"] <= 0.5
    assert not rep["crashed"] and not rep["armed_at_end"]


def test_warp_enters_a_moving_trajectory_from_rest() -> None:
    helix = tr.helix()
    w = tr.Warp(2.0)
    start = w.ref(helix, 0.0)
    assert start.p == pytest.approx(helix.sample(0.0).p)
    assert start.v == pytest.approx(np.zeros(3)) and start.a == pytest.approx(np.zeros(3))
    for t in (2.0 - 1e-6, 2.0 + 1e-6):  # joins the trajectory at full speed, delayed by 1 s
        r = w.ref(helix, t)
        assert r.v == pytest.approx(helix.sample(t - 1.0).v, abs=1e-4)
        assert r.a == pytest.approx(helix.sample(t - 1.0).a, abs=1e-3)
    for t in (0.3, 1.1, 1.8):
        assert _num(lambda s: w.ref(helix, s).p, t) == pytest.approx(w.ref(helix, t).v, abs=1e-5)
        assert _num(lambda s: w.ref(helix, s).v, t) == pytest.approx(w.ref(helix, t).a, abs=1e-4)
        assert _num(lambda s: w.ref(helix, s).a, t) == pytest.approx(w.ref(helix, t).j, abs=1e-3)
