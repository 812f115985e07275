"""Linear MPC (thesis ch. 5.4) on the LQR's error model, with the vehicle's acceleration limits.

Per axis the state is the LQR's x = (int e, e, de/dt, a - a_ref) (lqr.py: a double integrator
behind the attitude loop's first-order lag); over a horizon of N steps at the controller's rate
the MPC minimises sum x'Qx + u'Ru + x_N' P x_N subject to the model and to box limits on the
commanded acceleration a_ref + u: horizontally what the firmware's offboard tilt limit allows,
vertically between 10 % of the weight and THR_MAX. P is the Riccati solution of the same Q and
R, so while no limit is active the first move equals the LQR's (tests/test_lab_mpc.py checks
that); the MPC differs where the limits bind (a steep manoeuvre, a strong gust), as a
constrained optimum instead of a clipped linear law. The QP (N = 20 inputs per axis, condensed)
goes to OSQP (the `lab` extra) or to the small active-set box-QP solver below (`solver="numpy"`,
exact for this problem: a convex quadratic under bounds on each variable).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from megafc.lab.controllers.base import Setpoint, ThrustModel, setpoint_from_accel
from megafc.lab.controllers.lqr import Lqr, axis_model, dare
from megafc.lab.trajectory import Ref


class SolverMissing(RuntimeError):
    """OSQP is not installed (pip install -e 'host[lab]')."""


def have_osqp() -> bool:
    try:
        import osqp  # noqa: F401
    except ImportError:
        return False
    return True


def box_qp(h: np.ndarray, f: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           max_iter: int = 100) -> np.ndarray:
    """argmin u'Hu/2 + f'u subject to lo <= u <= hi, H positive definite (primal active set).

    Each round solves the free variables with the bound ones fixed; a free variable that leaves
    its box is fixed at the bound it crossed (the step is cut at the first crossing, so the
    cost falls every round), and a bound variable whose multiplier has the wrong sign is
    released. Terminates at the KKT point; `max_iter` only guards against cycling.
    """
    n = len(f)
    u = np.clip(np.zeros(n), lo, hi)
    bound = np.zeros(n, bool)
    bound[(u == lo) & (lo > 0)] = True
    bound[(u == hi) & (hi < 0)] = True
    for _ in range(max_iter):
        free = ~bound
        target = u.copy()
        if free.any():
            rhs = -(f[free] + h[np.ix_(free, bound)] @ u[bound])
            target[free] = np.linalg.solve(h[np.ix_(free, free)], rhs)
        step = target - u
        # the largest fraction of the step that keeps every free variable in its box
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(free & (step > 1e-15), (hi - u) / step, np.inf)
            down = np.where(free & (step < -1e-15), (lo - u) / step, np.inf)
        lim = np.minimum(up, down)
        alpha = min(1.0, float(lim.min())) if n else 1.0
        u = u + alpha * step
        if alpha < 1.0:
            k = int(np.argmin(lim))
            u[k] = hi[k] if step[k] > 0 else lo[k]
            bound[k] = True
            continue
        g = h @ u + f  # multipliers of the bound variables: -g at an upper, +g at a lower bound
        wrong = bound & (((np.isclose(u, lo)) & (g < -1e-12)) | ((np.isclose(u, hi)) & (g > 1e-12)))
        if not wrong.any():
            return u
        bound[int(np.argmax(np.where(wrong, np.abs(g), -1.0)))] = False
    return u


class _Osqp:
    def __init__(self, h: np.ndarray) -> None:
        try:
            import osqp
            from scipy import sparse
        except ImportError as e:
            raise SolverMissing("the mpc controller needs OSQP: pip install -e 'host[lab]' "
                                "(or the built-in solver: --mpc-solver numpy)") from e
        self.prob = osqp.OSQP()
        self.h = h
        n = h.shape[0]
        self.prob.setup(sparse.csc_matrix(h), np.zeros(n), sparse.identity(n, format="csc"),
                        -np.ones(n), np.ones(n), verbose=False, eps_abs=1e-7, eps_rel=1e-7,
                        polishing=False, warm_starting=True)

    def solve(self, f: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        self.prob.update(q=f, l=lo, u=hi)
        res = self.prob.solve(raise_error=False)
        x = np.asarray(res.x, float)
        if not np.all(np.isfinite(x)):  # not solved (cannot happen for a feasible box QP)
            return _Numpy(self.h).solve(f, lo, hi)
        return x


class _Numpy:
    def __init__(self, h: np.ndarray) -> None:
        self.h = h

    def solve(self, f: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        return box_qp(self.h, f, lo, hi)


def condensed(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float, p: np.ndarray,
              n: int) -> tuple[np.ndarray, np.ndarray]:
    """H and F of the condensed QP: cost(U) = U'HU/2 + (F x0)'U + const over the horizon."""
    nx = a.shape[0]
    phi = np.zeros((n * nx, nx))
    gam = np.zeros((n * nx, n))
    ak = np.eye(nx)
    for k in range(n):
        ak = a @ ak
        phi[k * nx:(k + 1) * nx] = ak
        for j in range(k + 1):
            gam[k * nx:(k + 1) * nx, j] = (np.linalg.matrix_power(a, k - j) @ b)[:, 0]
    qbar = np.kron(np.eye(n), q)
    qbar[-nx:, -nx:] = p
    h = 2.0 * (gam.T @ qbar @ gam + r * np.eye(n))
    return h, 2.0 * gam.T @ qbar @ phi


class MpcCore:
    """The per-axis QPs; `move(x, lo, hi)` is the first optimal input per axis."""

    def __init__(self, rate_hz: float, tau: np.ndarray, q: tuple[float, ...], r: float,
                 horizon: int, solver: str) -> None:
        self.h: list[np.ndarray] = []
        self.f: list[np.ndarray] = []
        self.solvers: list[Any] = []
        for t_ax in tau:
            a, b = axis_model(1.0 / rate_hz, float(t_ax))
            p = dare(a, b, np.diag(q), np.array([[r]]))
            h, f = condensed(a, b, np.diag(q), r, p, horizon)
            self.h.append(h)
            self.f.append(f)
            self.solvers.append(_Osqp(h) if solver == "osqp" else _Numpy(h))
        self.horizon = horizon

    def move(self, x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """x: 4 x 3 (state per axis), lo/hi: per-axis bounds on u; the first moves (3,)."""
        out = np.zeros(3)
        for i in range(3):
            n = self.horizon
            u = self.solvers[i].solve(self.f[i] @ x[:, i], np.full(n, lo[i]), np.full(n, hi[i]))
            out[i] = u[0]
        return out


class Mpc(Lqr):
    name = "mpc"

    def __init__(self, model: ThrustModel, rate_hz: float = 100.0, horizon: int = 20,
                 solver: str = "osqp", **kw: Any) -> None:
        super().__init__(model, rate_hz=rate_hz, **kw)
        self.q_diag = kw.get("q", (3000.0, 1000.0, 30.0, 0.1))
        self.core = MpcCore(rate_hz, self.tau, self.q_diag, float(kw.get("r", 1.0)), horizon,
                            solver)

    def limits(self, ref: Ref) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on u = a_cmd - a_ref per axis from tilt and thrust limits (NED, z down)."""
        m, g = self.model.mass, self.model.gravity
        a_xy = g * math.tan(self.model.max_tilt)
        f_max = (self.model.max_fraction / self.model.hover_fraction) ** 2 * m * g  # T ~ u^2
        a_up = f_max / m - g  # the most upward (negative z) acceleration the rotors give
        lo = np.array([-a_xy, -a_xy, -a_up]) - ref.a
        hi = np.array([a_xy, a_xy, 0.9 * g]) - ref.a
        return lo, np.maximum(hi, lo)

    def _law(self, e: np.ndarray, de: np.ndarray, ref: Ref, dt: float,
             extra: np.ndarray | None = None) -> Setpoint:
        if extra is None:
            self.integ = np.clip(self.integ + e * dt, -self.i_max, self.i_max)
        x = np.stack([self.integ, e, de, self.a_est - ref.a])
        lo, hi = self.limits(ref)
        if extra is not None:
            lo, hi = lo - extra, hi - extra
        du = self.core.move(x, lo, hi)
        acc = ref.a + self.tau * ref.j + du
        if extra is not None:
            acc = acc + extra
        sp = setpoint_from_accel(acc, ref.yaw, self.model)
        self.a_cmd = np.array(sp.accel)
        self.saturated = sp.saturated
        self.a_est += (self.a_cmd - self.a_est) * (1.0 - np.exp(-dt / self.tau))
        return sp

