"""Reference trajectories with their derivatives (for feed-forward), in the plant's NED frame.

Every trajectory is sampled as `Ref(p, v, a, yaw)`: position [m], velocity [m/s], acceleration
[m/s^2] (NED: z down, so climbing is negative z), and a yaw reference [rad]. The thesis gives
them with z up; they are converted here once, and flown above a base altitude so that the
runner can take off to the start point and land at the end.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

Vec = np.ndarray


@dataclass(frozen=True)
class Ref:
    p: Vec
    v: Vec
    a: Vec
    j: Vec = field(default_factory=lambda: np.zeros(3))  # jerk [m/s^3]
    yaw: float = 0.0


@dataclass(frozen=True)
class Trajectory:
    name: str
    duration: float  # s
    sample: Callable[[float], Ref]
    rms_window: tuple[float, float]  # s: the part of the run the errors are scored over
    description: str
    # A landing trajectory ends on the pad: the runner scores the touchdown against it and
    # flies no landing of its own.
    pad: Pad | None = None

    @property
    def start(self) -> Ref:
        return self.sample(0.0)


def _up(x: float, y: float, z_up: float) -> Vec:
    return np.array([x, y, -z_up])


def helix(base_alt: float = 1.0, duration: float = 20.0) -> Trajectory:
    """Thesis Eq. 5.121: x = 5 cos(pi t / 9), y = 5 sin(pi t / 9), z = t (above base_alt)."""
    w = math.pi / 9.0

    def f(t: float) -> Ref:
        c, s = math.cos(w * t), math.sin(w * t)
        return Ref(_up(5 * c, 5 * s, base_alt + t), _up(-5 * w * s, 5 * w * c, 1.0),
                   _up(-5 * w * w * c, -5 * w * w * s, 0.0),
                   _up(5 * w**3 * s, -5 * w**3 * c, 0.0))

    return Trajectory("helix", duration, f, (3.0, min(18.0, duration)),
                      f"helix of radius 5 m, one turn in 18 s, climbing 1 m/s from {base_alt} m")


def lissajous(base_alt: float = 1.0, duration: float = 30.0) -> Trajectory:
    """Thesis ch. 3: x = 5 cos(0.35 t), y = 10 sin(0.28 t), z = 8 (1 - exp(-0.35 t))."""

    def f(t: float) -> Ref:
        e = math.exp(-0.35 * t)
        return Ref(_up(5 * math.cos(0.35 * t), 10 * math.sin(0.28 * t), base_alt + 8 * (1 - e)),
                   _up(-1.75 * math.sin(0.35 * t), 2.8 * math.cos(0.28 * t), 2.8 * e),
                   _up(-0.6125 * math.cos(0.35 * t), -0.784 * math.sin(0.28 * t), -0.98 * e),
                   _up(0.214375 * math.sin(0.35 * t), -0.21952 * math.cos(0.28 * t), 0.343 * e))

    return Trajectory("lissajous", duration, f, (3.0, duration),
                      "Lissajous 5 m x 10 m, climbing to 8 m above the start")


def line(length: float = 4.0, duration: float = 5.0, alt: float = 1.5) -> Trajectory:
    """A straight line along x, flown as one minimum-jerk move, then held (a test trajectory)."""
    seg = min_jerk(_up(0.0, 0.0, alt), _up(length, 0.0, alt), duration)

    return Trajectory("line", duration + 2.0, seg, (0.0, duration + 2.0),
                      f"straight line, {length} m along x in {duration} s, {alt} m up")


def hover(alt: float = 1.5, duration: float = 8.0) -> Trajectory:
    """Hold one point (a test trajectory)."""

    def f(t: float) -> Ref:
        return Ref(_up(0.0, 0.0, alt), np.zeros(3), np.zeros(3))

    return Trajectory("hover", duration, f, (1.0, duration), f"hold a point {alt} m up")


@dataclass(frozen=True)
class Warp:
    """Trajectory time tau(t) that starts at rest and runs at full speed after `ramp` s:
    dtau/dt = 3 r^2 - 2 r^3 (r = t / ramp) rises smoothly from 0 to 1, so a trajectory that
    starts moving is entered without a step in velocity or acceleration. After the ramp
    tau = t - ramp / 2 (`delay`)."""

    ramp: float

    @property
    def delay(self) -> float:
        return self.ramp / 2.0

    def tau(self, t: float) -> float:
        R = self.ramp
        if R <= 0.0 or t >= R:
            return t - self.delay
        t = max(t, 0.0)
        return t**3 / R**2 - t**4 / (2 * R**3)

    def ref(self, traj: Trajectory, t: float) -> Ref:
        R = self.ramp
        r = traj.sample(self.tau(t))
        if R <= 0.0 or t >= R:
            return r
        t = max(t, 0.0)
        d1 = 3 * t**2 / R**2 - 2 * t**3 / R**3
        d2 = 6 * t / R**2 - 6 * t**2 / R**3
        d3 = 6 / R**2 - 12 * t / R**3
        return Ref(r.p, r.v * d1, r.a * d1 * d1 + r.v * d2,
                   r.j * d1**3 + 3 * r.a * d1 * d2 + r.v * d3, r.yaw)


def min_jerk(p0: Vec, p1: Vec, duration: float) -> Callable[[float], Ref]:
    """Rest-to-rest minimum-jerk segment p0 -> p1 (s = 10 r^3 - 15 r^4 + 6 r^5, r = t / T)."""
    d = np.asarray(p1, float) - np.asarray(p0, float)

    def f(t: float) -> Ref:
        r = min(max(t / duration, 0.0), 1.0)
        s = 10 * r**3 - 15 * r**4 + 6 * r**5
        ds = (30 * r**2 - 60 * r**3 + 30 * r**4) / duration
        dds = (60 * r - 180 * r**2 + 120 * r**3) / duration**2
        ddds = (60 - 360 * r + 360 * r**2) / duration**3 if 0.0 < t < duration else 0.0
        return Ref(p0 + s * d, ds * d, dds * d, ddds * d)

    return f


def quintic(p0: Vec, v0: Vec, a0: Vec, p1: Vec, v1: Vec, a1: Vec,
            duration: float) -> Callable[[float], Ref]:
    """The minimum-jerk polynomial (thesis Eqs. 6.14-6.19) between full boundary states.

    In normalised time r = t / T: x = sum c_k r^k with c0..c2 from the initial state and c3..c5
    from the final one; with v1 = a1 = 0 these are the thesis's Eq. 6.19 coefficients. Past T
    the final state is extrapolated at constant velocity (a moving target keeps moving).
    """
    T = duration
    x0, dx0, ddx0 = (np.asarray(a, float) for a in (p0, v0, a0))
    x1, dx1, ddx1 = (np.asarray(a, float) for a in (p1, v1, a1))
    c0, c1, c2 = x0, T * dx0, T * T * ddx0 / 2.0
    # The three end conditions at r = 1 for c3, c4, c5 (position, velocity, acceleration).
    rhs = np.stack([x1 - c0 - c1 - c2, T * dx1 - c1 - 2 * c2, T * T * ddx1 - 2 * c2])
    c3, c4, c5 = np.linalg.solve(np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0],
                                           [6.0, 12.0, 20.0]]), rhs)

    def f(t: float) -> Ref:
        if t >= T:
            return Ref(x1 + dx1 * (t - T), dx1.copy(), np.zeros(3))
        r = max(t, 0.0) / T
        p = c0 + r * (c1 + r * (c2 + r * (c3 + r * (c4 + r * c5))))
        v = (c1 + r * (2 * c2 + r * (3 * c3 + r * (4 * c4 + r * 5 * c5)))) / T
        a = (2 * c2 + r * (6 * c3 + r * (12 * c4 + r * 20 * c5))) / T**2
        j = (6 * c3 + r * (24 * c4 + r * 60 * c5)) / T**3
        return Ref(p, v, a, j)

    return f


# ---- spline through waypoints around static obstacles (thesis ch. 6.1.2, used in ch. 5.3) ----

@dataclass(frozen=True)
class Box:
    """An axis-aligned obstacle: lower and upper corners in NED [m] (z down: lo[2] < hi[2])."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def distance(self, p: Vec) -> float:
        """Euclidean distance from p to the box (0 inside)."""
        d = np.maximum(np.maximum(np.array(self.lo) - p, p - np.array(self.hi)), 0.0)
        return float(np.linalg.norm(d))


# Two columns from the ground to 6 m and a 3 m wall across the way; the waypoints (z up, above
# the ground) pass between the columns and climb over the wall. Defined here, not taken from
# the thesis (its Fig. 6-1 gives blocks without coordinates).
SPLINE_OBSTACLES = (
    Box((2.0, -1.0, -6.0), (4.0, 1.0, 0.0)),
    Box((6.0, 0.0, -6.0), (8.0, 2.0, 0.0)),
    Box((9.5, -4.0, -3.0), (10.0, 4.0, 0.0)),
)
SPLINE_WAYPOINTS_UP = ((0.0, 0.0, 2.0), (2.5, -3.0, 2.5), (5.0, -1.0, 3.0), (7.5, -1.5, 3.5),
                       (9.75, -0.5, 4.3), (12.5, 0.5, 3.0))


def cubic_spline(points: Sequence[Vec], times: Sequence[float]) -> Callable[[float], Ref]:
    """Clamped cubic spline (thesis Eqs. 6.4-6.6: one cubic per segment, continuous position
    and velocity; here also continuous acceleration), at rest at both ends.

    The knot velocities solve the tridiagonal system of C2 continuity; each segment is then the
    cubic Hermite polynomial between its knots.
    """
    pts = np.array(points, float)
    ts = np.array(times, float)
    h = np.diff(ts)
    n = len(pts)
    m = np.zeros((n, n))
    rhs = np.zeros((n, 3))
    m[0, 0] = m[-1, -1] = 1.0  # clamped: zero velocity at both ends
    for i in range(1, n - 1):
        m[i, i - 1] = 1.0 / h[i - 1]
        m[i, i] = 2.0 * (1.0 / h[i - 1] + 1.0 / h[i])
        m[i, i + 1] = 1.0 / h[i]
        rhs[i] = 3.0 * ((pts[i] - pts[i - 1]) / h[i - 1] ** 2 + (pts[i + 1] - pts[i]) / h[i] ** 2)
    vel = np.linalg.solve(m, rhs)

    def f(t: float) -> Ref:
        t = min(max(t, ts[0]), ts[-1])
        i = min(int(np.searchsorted(ts, t, side="right")) - 1, n - 2)
        dt = h[i]
        s = (t - ts[i]) / dt
        p0, p1, v0, v1 = pts[i], pts[i + 1], vel[i] * dt, vel[i + 1] * dt
        # Hermite basis in s; derivatives by the chain rule (ds/dt = 1 / dt).
        a3 = 2 * p0 - 2 * p1 + v0 + v1
        a2 = -3 * p0 + 3 * p1 - 2 * v0 - v1
        p = p0 + s * (v0 + s * (a2 + s * a3))
        v = (v0 + s * (2 * a2 + s * 3 * a3)) / dt
        a = (2 * a2 + 6 * a3 * s) / dt**2
        j = 6 * a3 / dt**3 if ts[0] < t < ts[-1] else np.zeros(3)
        return Ref(p, v, a, j)

    return f


def spline(cruise: float = 1.5) -> Trajectory:
    """The waypoint spline around SPLINE_OBSTACLES, timed by chord length at a cruise speed."""
    pts = [_up(*w) for w in SPLINE_WAYPOINTS_UP]
    chords = [float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(pts)]
    # The end segments take longer: the vehicle starts and stops at rest there.
    seg = [max(1.5, c / cruise) * (1.6 if k in (0, len(chords) - 1) else 1.0)
           for k, c in enumerate(chords)]
    times = np.concatenate([[0.0], np.cumsum(seg)])
    f = cubic_spline(pts, list(times))
    dur = float(times[-1]) + 2.0
    return Trajectory("spline", dur, f, (0.0, dur),
                      f"3D spline through {len(pts)} waypoints around {len(SPLINE_OBSTACLES)} "
                      f"obstacles, {float(times[-1]):.1f} s")


# ---- landing on a moving pad (thesis ch. 6.1.3, 6.2 and 6.3) ----

@dataclass(frozen=True)
class Pad:
    """The landing pad: a flat plate on the ground (z = 0) driving a straight line."""

    p0: tuple[float, float] = (4.0, 2.0)  # m, north/east at the start of the approach
    v: tuple[float, float] = (0.4, 0.3)  # m/s: 0.5 m/s over the ground

    def position(self, t: float) -> Vec:
        return np.array([self.p0[0] + self.v[0] * t, self.p0[1] + self.v[1] * t, 0.0])

    def velocity(self, t: float) -> Vec:
        del t
        return np.array([self.v[0], self.v[1], 0.0])


# Fuzzy velocity decision (thesis ch. 6.2, Fig. 6-3): the distance to the pad and the vehicle's
# speed relative to it, three triangular sets each, give the average approach speed V
# (Sugeno singletons, m/s); T = d / V + T_min (Eq. 6.25). Far away it flies fast, close to the
# pad slowly; a vehicle already moving fast is given a higher V so that the plan does not
# brake harder than it must.
FUZZY_D = np.array([0.0, 2.0, 5.0])  # NEAR, MID, FAR [m]
FUZZY_S = np.array([0.0, 0.75, 1.5])  # SLOW, MEDIUM, FAST [m/s]
FUZZY_V = np.array([[0.30, 0.40, 0.50],
                    [0.60, 0.80, 1.00],
                    [0.90, 1.20, 1.50]])
T_MIN = 1.0  # s: Eq. 6.25's safety margin
TOUCH_SPEED = 0.3  # m/s: the plan arrives at the pad's surface still descending this fast


def _tri3(x: float, peaks: np.ndarray) -> np.ndarray:
    """Degrees of three triangular sets with the given peaks, shoulders at both ends."""
    x = min(max(x, float(peaks[0])), float(peaks[-1]))
    mu = np.zeros(3)
    for k in range(2):
        if peaks[k] <= x <= peaks[k + 1]:
            w = (x - peaks[k]) / (peaks[k + 1] - peaks[k])
            mu[k], mu[k + 1] = 1.0 - w, w
            break
    return mu


def fuzzy_speed(distance: float, speed: float) -> float:
    """The fuzzy decision maker's average approach speed V [m/s]."""
    w = np.outer(_tri3(distance, FUZZY_D), _tri3(speed, FUZZY_S))
    return float((w * FUZZY_V).sum() / w.sum())


class Landing:
    """The thesis's Algorithm 3: every camera frame (10 Hz) the pad's pose estimate is updated,
    the fuzzy decision maker gives V, T = d / V + T_min, and a new minimum-jerk plan runs from
    the current reference state to where the pad will be at T, arriving with the pad's
    velocity and TOUCH_SPEED downwards. In the last REPLAN_STOP seconds the plan is frozen
    (a shrinking T would otherwise chase itself).

    The pad's pose is measured as the thesis's ArUco estimate is (within 4 cm): Gaussian noise
    of POSE_SIGMA on each camera frame, filtered by a constant-velocity Kalman filter per axis.
    The plan starts from its own reference state, not from the vehicle's estimate: a
    re-plan from a noisy estimate would feed the sensor noise into the reference that the
    tracking controller follows.
    """

    REPLAN_S = 0.1
    REPLAN_STOP = 1.2
    POSE_SIGMA = 0.02

    def __init__(self, start: Vec, pad: Pad, rng: np.random.Generator) -> None:
        self.pad = pad
        self.rng = rng
        self.start = np.asarray(start, float)
        self._plan: Callable[[float], Ref] = lambda t: Ref(self.start.copy(), np.zeros(3),
                                                           np.zeros(3))
        self._plan_t0 = 0.0
        self._plan_T = math.inf
        self._next = 0.0
        self._frozen = False
        self._x = np.zeros((2, 2))  # per horizontal axis: position, velocity of the pad
        self._P = np.tile(np.diag([1.0, 1.0]), (2, 1, 1))
        self._t_pad = -1.0
        self._target = self.start.copy()
        self._target_v = np.zeros(3)
        self.speeds: list[tuple[float, float, float]] = []  # (t, V, T) of every re-plan

    def _measure_pad(self, t: float) -> None:
        z = self.pad.position(t)[:2] + self.rng.normal(0.0, self.POSE_SIGMA, 2)
        if self._t_pad < 0.0:
            self._x[:, 0] = z
            self._t_pad = t
            return
        dt = t - self._t_pad
        self._t_pad = t
        F = np.array([[1.0, dt], [0.0, 1.0]])
        Q = 0.05**2 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        for i in range(2):
            x = F @ self._x[i]
            P = F @ self._P[i] @ F.T + Q
            k = P[:, 0] / (P[0, 0] + self.POSE_SIGMA**2)
            self._x[i] = x + k * (z[i] - x[0])
            self._P[i] = P - np.outer(k, P[0, :])

    def pad_estimate(self, t: float) -> tuple[Vec, Vec]:
        dt = t - self._t_pad
        return (np.array([*(self._x[:, 0] + self._x[:, 1] * dt), 0.0]),
                np.array([*self._x[:, 1], 0.0]))

    def sample(self, t: float) -> Ref:
        while t + 1e-9 >= self._next:
            tc = self._next
            self._next += self.REPLAN_S
            self._measure_pad(tc)
            if self._plan_t0 + self._plan_T - tc < self.REPLAN_STOP:
                self._frozen = True
            if not self._frozen and tc >= 0.5:  # a few frames for the pad's velocity first
                self._replan(tc)
        ref = self._plan(t - self._plan_t0)
        if self._frozen:
            # The frozen plan assumed the pad would be at target - v (t_f - t); the camera goes
            # on measuring it: shift the plan horizontally by what the pad did differently.
            p_est, _ = self.pad_estimate(t)
            t_f = self._plan_t0 + self._plan_T
            assumed = self._target - self._target_v * max(t_f - t, 0.0)
            shift = np.array([p_est[0] - assumed[0], p_est[1] - assumed[1], 0.0])
            ref = Ref(ref.p + shift, ref.v, ref.a, ref.j)
        if self._frozen and t - self._plan_t0 >= self._plan_T:
            # Past the plan: keep descending onto the pad as it moves (contact ends the run).
            extra = t - self._plan_t0 - self._plan_T
            p, v = self.pad_estimate(t)
            return Ref(np.array([p[0], p[1], TOUCH_SPEED * extra]),
                       np.array([v[0], v[1], TOUCH_SPEED]), np.zeros(3))
        return ref

    def _replan(self, tc: float) -> None:
        now = self._plan(tc - self._plan_t0)
        pad_p, pad_v = self.pad_estimate(tc)
        d = float(np.linalg.norm(pad_p - now.p))
        s = float(np.linalg.norm(now.v - pad_v))
        v_avg = fuzzy_speed(d, s)
        T = d / v_avg + T_MIN
        if self._plan_T < math.inf:
            # The time to go may grow by at most half the time that passed: otherwise a plan
            # that keeps asking for T_MIN more would never arrive.
            T = min(T, self._plan_t0 + self._plan_T - tc + 0.5 * self.REPLAN_S)
        target = pad_p + pad_v * T
        v_end = np.array([pad_v[0], pad_v[1], TOUCH_SPEED])
        self._plan = quintic(now.p, now.v, now.a, target, v_end, np.zeros(3), T)
        self._target, self._target_v = target, np.array([pad_v[0], pad_v[1], 0.0])
        self._plan_t0, self._plan_T = tc, T
        self.speeds.append((tc, v_avg, T))


def landing(rng: np.random.Generator | None = None, alt: float = 3.0) -> Trajectory:
    """Approach and touchdown on the moving pad from a hover `alt` m above the origin."""
    pad = Pad()
    land = Landing(_up(0.0, 0.0, alt), pad, rng if rng is not None else np.random.default_rng(0))
    return Trajectory("landing", 40.0, land.sample, (0.0, 40.0),
                      f"minimum-jerk approach with fuzzy velocity onto a pad driving at "
                      f"{math.hypot(*pad.v):.1f} m/s, from {alt} m up", pad=pad)


NAMES = ("helix", "lissajous", "spline", "landing", "line", "hover")


def build(name: str, rng: np.random.Generator | None = None) -> Trajectory:
    """The named trajectory; `rng` draws the landing's pad-pose noise (the others have none)."""
    if name == "helix":
        return helix()
    if name == "lissajous":
        return lissajous()
    if name == "spline":
        return spline()
    if name == "landing":
        return landing(rng)
    if name == "line":
        return line()
    if name == "hover":
        return hover()
    raise ValueError(f"unknown trajectory {name!r} (one of {', '.join(NAMES)})")
