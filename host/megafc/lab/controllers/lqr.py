"""LQR tracking and LQG (LQR + Kalman estimator with a disturbance state), thesis ch. 3.4 / 5.3.

Per axis, the translational dynamics seen through the firmware's attitude loop are a double
integrator behind a first-order lag: the acceleration follows the command with time constant
`tau` (the attitude loop's response). The error state is (int e, e, de/dt, a - a_ref) with
e = p_ref - p; the gain comes from the discrete Riccati equation at the controller's rate. The
thesis re-solves the Riccati equation around the current linearisation; for this translational
model the linearisation does not change with the operating point (thrust and tilt enter only
through the exact force-to-attitude map of base.py), so it is solved once per controller.

LQG adds the thesis's Kalman estimator: position feedback only (the estimator builds its own
velocity), and an extra state per axis for the unknown acceleration that wind and thrust error
apply, which the control law cancels. That is where the "adaptive" part of adaptive LQG lives:
the disturbance estimate adapts the feed-forward to the conditions.

The estimator fuses two sensors, as the thesis's observer fuses asynchronous ones: the late
mocap positions, and, where the feedback carries it, the board's own acceleration (IMU specific
force rotated by the firmware's attitude, 50 Hz; `feedback.ImuStream`). Measured acceleration
minus what the commands explain is the disturbance itself, without the lag of differentiating
positions twice. That includes the thrust model's own error: in flight the rotors' faster
spin-up than spin-down rectifies the firmware's ESC jitter into ~13 % more thrust than the
static map gives, and it changes with the manoeuvre. Innovations beyond 3 sigma are rejected
(a manoeuvre the lag model does not describe is not wind), and nothing is learned on the
ground or while the thrust is clipped, the disturbance and its covariance held (anti-windup,
see `_fuse`). Measured on the helix in strong wind, 20 seeds: 2.68 cm mean without the hold
(three seeds with 19-24 cm episodes), 2.24 cm with it (README).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from megafc.lab.controllers.base import Setpoint, State, ThrustModel, setpoint_from_accel
from megafc.lab.trajectory import Ref


def dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray,
         iters: int = 5000, tol: float = 1e-10) -> np.ndarray:
    """Gain K of u = -K x for x' = A x + B u, by iterating the discrete Riccati equation."""
    p = dare(a, b, q, r, iters, tol)
    bp = b.T @ p
    return np.linalg.solve(r + bp @ b, bp @ a)


def dare(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray,
         iters: int = 5000, tol: float = 1e-10) -> np.ndarray:
    """The discrete algebraic Riccati equation's solution P, by iteration."""
    p = q.copy()
    for _ in range(iters):
        bp = b.T @ p
        k = np.linalg.solve(r + bp @ b, bp @ a)
        p_new = q + a.T @ p @ (a - b @ k)
        if np.max(np.abs(p_new - p)) < tol * max(1.0, float(np.max(np.abs(p)))):
            p = p_new
            break
        p = p_new
    return p


def axis_model(dt: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of (int e, e, de, da) with de' = -da, da' = (u - da) / tau."""
    ac = np.array([[0.0, 1.0, 0.0, 0.0],
                   [0.0, 0.0, 1.0, 0.0],
                   [0.0, 0.0, 0.0, -1.0],
                   [0.0, 0.0, 0.0, -1.0 / tau]])
    bc = np.array([[0.0], [0.0], [0.0], [1.0 / tau]])
    # Van Loan: expm of the augmented matrix by scaling and squaring of a Taylor series.
    n = 4
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = ac * dt
    m[:n, n:] = bc * dt
    e = _expm(m)
    return e[:n, :n], e[:n, n:]


def _expm(m: np.ndarray) -> np.ndarray:
    s = max(0, math.ceil(math.log2(max(float(np.max(np.abs(m))), 1e-12))) + 4)
    a = m / (2**s)
    out = np.eye(m.shape[0])
    term = np.eye(m.shape[0])
    for k in range(1, 14):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


class Lqr:
    name = "lqr"

    def __init__(self, model: ThrustModel, rate_hz: float = 100.0, tau: float = 0.06,
                 tau_z: float = 0.02,
                 q: tuple[float, float, float, float] = (3000.0, 1000.0, 30.0, 0.1),
                 r: float = 1.0, i_max: float = 1.0) -> None:
        self.model = model
        self.rate_hz = rate_hz
        # Horizontal acceleration follows the attitude loop (~60 ms); vertical follows the
        # rotors' speed (12-25 ms time constants), a faster lag.
        self.tau = np.array([tau, tau, tau_z])
        gains = []
        for t_ax in self.tau:
            a, b = axis_model(1.0 / rate_hz, float(t_ax))
            gains.append(dlqr(a, b, np.diag(q), np.array([[r]]))[0])
        self.k = np.array(gains).T  # rows (k_int, k_e, k_de, k_da), one column per axis
        self.i_max = i_max
        self.reset()

    def reset(self) -> None:
        self.integ = np.zeros(3)
        self.saturated = False
        self.thrust_clipped = False
        self.a_est = np.zeros(3)  # the lagged acceleration the last commands produce
        self.a_cmd = np.zeros(3)
        self._lag_dt, self._lag = math.nan, np.zeros(3)  # the lag's step factor at _lag_dt

    def _law(self, e: np.ndarray, de: np.ndarray, ref: Ref, dt: float,
             extra: np.ndarray | None = None) -> Setpoint:
        if extra is None:  # with a disturbance estimate, that estimate is the integral action
            self.integ = np.clip(self.integ + e * dt, -self.i_max, self.i_max)
        da = self.a_est - ref.a
        k = self.k
        # du = -K x, x = (int e, e, de, da), the acceleration on top of the reference's; K comes
        # out negative in e (a vehicle behind its reference, e > 0, must accelerate).
        du = -(k[0] * self.integ + k[1] * e + k[2] * de + k[3] * da)
        acc = ref.a + self.tau * ref.j + du
        if extra is not None:
            acc = acc + extra
        sp = setpoint_from_accel(acc, ref.yaw, self.model)
        self.a_cmd = np.array(sp.accel)
        self.saturated = sp.saturated
        m = self.model
        self.thrust_clipped = (sp.thrust >= m.max_fraction - 1e-9 or
                               sp.accel[2] >= 0.9 * m.gravity - 1e-9)
        if dt != self._lag_dt:
            self._lag_dt, self._lag = dt, 1.0 - np.exp(-dt / self.tau)
        self.a_est += (self.a_cmd - self.a_est) * self._lag
        return sp

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        return self._law(ref.p - state.p, ref.v - state.v, ref, dt)


class Lqg(Lqr):
    """LQR on the state of its own Kalman filter (position in; velocity and wind estimated)."""

    name = "lqg"
    ACC_GATE = 3.0

    def __init__(self, model: ThrustModel, rate_hz: float = 100.0, pos_sigma: float = 1e-3,
                 accel_sigma: float = 0.5, dist_sigma: float = 2.0,
                 dist_rate_sigma: float = 0.0, dist_lead: float = 0.0,
                 acc_meas_sigma: float = 0.3, acc_z: bool = True, hold_s: float = 0.15,
                 **kw: Any) -> None:
        self.acc_axes = np.array([True, True, acc_z])
        self.q_rate = dist_rate_sigma**2  # (reset, called by the base class, reads it)
        self.r_acc = acc_meas_sigma**2 if acc_meas_sigma > 0 else math.inf
        super().__init__(model, rate_hz=rate_hz, **kw)
        self.pos_sigma = pos_sigma
        self.q_acc = accel_sigma**2
        self.q_dist = dist_sigma**2
        self.dist_lead = dist_lead
        self.hold_s = hold_s  # s: no disturbance learned this long after a clipped thrust
        self.reset()

    def reset(self) -> None:
        super().reset()
        # per axis: position, velocity, disturbance acceleration and its rate
        self.x: np.ndarray | None = None
        self.p_cov = np.tile(np.diag([1e-4, 1.0, 1.0, 1.0 if self.q_rate > 0 else 0.0]),
                             (3, 1, 1))
        self.t_x = 0.0  # time of the estimate in x
        self.u_hist: list[tuple[float, np.ndarray]] = []  # (from time, lagged accel) since t_x
        self.ground_z = 0.0
        self.a_est_at_meas = np.zeros(3)
        self.t_acc = 0.0
        # (t, lagged accel model, the setpoint was clipped) of the last control steps
        self.a_hist: deque[tuple[float, np.ndarray, bool]] = deque(maxlen=16)
        self._models: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _model(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F', B, Q) of a step of dt. The steps are whole ticks and sensor periods, a handful
        of distinct values, so they are kept (building them cost more than using them)."""
        m = self._models.get(dt)
        if m is None:
            f = np.array([[1.0, dt, dt * dt / 2, dt**3 / 6], [0.0, 1.0, dt, dt * dt / 2],
                          [0.0, 0.0, 1.0, dt], [0.0, 0.0, 0.0, 1.0]])
            m = (f.T.copy(), np.array([dt * dt / 2, dt, 0.0, 0.0]),
                 np.diag([0.0, self.q_acc * dt, self.q_dist * dt, self.q_rate * dt]))
            if len(self._models) < 256:
                self._models[dt] = m
        return m

    def _predict(self, x: np.ndarray, dt: float, u: np.ndarray) -> np.ndarray:
        ft, b, _ = self._model(dt)
        return np.asarray(x @ ft + u[:, None] * b)

    def _predict_cov(self, pc: np.ndarray, dt: float, hold: bool = False) -> np.ndarray:
        ft, _, qm = self._model(dt)
        if hold:  # the disturbance is held: its uncertainty does not grow either
            qm = qm.copy()
            qm[2:, 2:] = 0.0
        return np.asarray(ft.T @ pc @ ft + qm)

    def _estimate(self, state: State) -> np.ndarray:
        """The raw, late measurements fused at their own time stamps; the estimate then run
        forward to now with the commands sent since (the latency of the sensor is known)."""
        if state.p_meas is None:
            raise ValueError("lqg needs raw position measurements")
        if self.x is None:
            self.x = np.zeros((3, 4))
            self.x[:, 0] = state.p_meas
            self.t_x = state.t_meas
            self.ground_z = float(state.p_meas[2])
        elif state.t_meas > self.t_x + 1e-9:
            self._fuse(self.x, state.p_meas, state.t_meas)
        if state.a_meas is not None and state.t_acc > self.t_acc and math.isfinite(self.r_acc):
            self._fuse_accel(state.a_meas, state.t_acc)
        self.a_hist.append((state.t, self.a_est.copy(), self.thrust_clipped))
        self.a_est_at_meas = self.a_est.copy()
        assert self.x is not None
        return self._predict(self.x, max(state.t - self.t_x, 0.0), self.a_est)

    def _fuse_accel(self, a_meas: np.ndarray, t_acc: float) -> None:
        """The board's measured acceleration minus what the commands explain (their lagged
        model, averaged over the measurement's interval) is a direct measurement of the
        disturbance: no double differentiation of positions, so far less lag."""
        self.t_acc = t_acc
        span = [(a, sat) for t, a, sat in self.a_hist
                if t_acc - 0.02 - 1e-9 <= t <= t_acc + 1e-9]
        window = [a for a, _ in span]
        # On the floor the IMU feels the floor's push; while the thrust is clipped the
        # thrust map is wrong (see _fuse), and what the model does not explain is not wind:
        # learning it there would wind the estimate up.
        if not window or self._on_ground or any(sat for _, sat in span):
            return
        assert self.x is not None
        z = a_meas - sum(window) / len(window)
        pc = self.p_cov
        s = pc[:, 2, 2] + self.r_acc
        innov = z - self.x[:, 2]
        # Horizontal axes only: vertically the thrust model's own error (10-15 % of the weight,
        # it changes with the thrust) dominates what the accelerometer says. And an innovation
        # beyond GATE sigma is a model failure (a manoeuvre the lag model does not describe),
        # not wind.
        use = self.acc_axes & (innov**2 < self.ACC_GATE**2 * s)
        if not use.any():
            return
        k = np.where(use[:, None], pc[:, :, 2] / s[:, None], 0.0)
        self.x = self.x + k * innov[:, None]
        self.p_cov = pc - k[:, :, None] * pc[:, None, 2, :]

    def _clipped_before(self, t_meas: float) -> bool:
        """A control step within `hold_s` before the measurement clipped the thrust."""
        t0 = t_meas - self.hold_s - 1e-9
        return any(sat for t, _, sat in self.a_hist if t0 <= t <= t_meas + 1e-9)

    @property
    def _on_ground(self) -> bool:
        return self.x is None or bool(self.x[2, 0] > self.ground_z - 0.2)

    def _fuse(self, x0: np.ndarray, p_meas: np.ndarray, t_meas: float) -> None:
        dt_m = t_meas - self.t_x
        x = self._predict(x0, dt_m, self.a_est_at_meas)
        clipped = self._clipped_before(t_meas)
        pc = self._predict_cov(self.p_cov, dt_m, hold=clipped)
        r = self.pos_sigma**2
        s = pc[:, 0, 0] + r
        k = pc[:, :, 0] / s[:, None]
        if clipped:
            # Anti-windup: while the thrust was clipped (THR_MAX, or the floor of 10 % of the
            # weight) the vehicle did not get what the model input says: the static thrust
            # map is least right at its ends (strong wind, seed 8: 1-4 m/s^2 up measured at
            # THR_MAX with 10-15 deg of tilt, where the map promises ~9).
            # Learning that as wind wound the estimate up by 5-10 m/s^2, and the law then
            # overshot into the opposite limit (the strong-wind helix's 10-24 cm episodes).
            # The disturbance and its uncertainty are held (a grown covariance would dump the
            # whole accumulated error into it on the first step after); position and velocity
            # still follow the measurement (Joseph form: the gain is not the optimal one).
            # At the tilt limit learning goes on: the firmware tracks the clipped attitude,
            # which is what the model input says, and holding there was measured worse
            # (2.58 cm mean over the 20 seeds against 2.24).
            k[:, 2:] = 0.0
            ikh = np.eye(4)[None] - k[:, :, None] * np.eye(4)[0][None, None, :]
            pc = ikh @ pc @ ikh.transpose(0, 2, 1) + r * k[:, :, None] * k[:, None, :]
        else:
            pc = pc - k[:, :, None] * pc[:, None, 0, :]
        x = x + k * (p_meas - x[:, 0])[:, None]
        # On the ground the rotors push against the floor: what the commands do not explain
        # is the floor, not wind, so the disturbance is learned only once airborne.
        if p_meas[2] > self.ground_z - 0.2:
            x[:, 2:] = 0.0
        self.x, self.p_cov, self.t_x = x, pc, t_meas

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        x = self._estimate(state)
        e = ref.p - x[:, 0]
        de = ref.v - x[:, 1]
        return self._law(e, de, ref, dt, extra=-(x[:, 2] + self.dist_lead * x[:, 3]))
