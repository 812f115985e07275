"""Adaptive RBF neural-network disturbance compensation (thesis ch. 5.5.3, Eqs. 5.61-5.88).

Per axis the model is  a = u + d  with d unknown (wind, thrust-model error, drag). With
e = p - p_ref the law is  u = a_ref - kv de - kp e - d_hat  (Eq. 5.64), d_hat = w^T h(e, de) from
an RBF network of Gaussian nodes (Eq. 5.60) whose weights follow the Lyapunov-derived adaptive law
dw/dt = gamma h E^T P B (Eq. 5.88), P solving A^T P + P A = -Q for the error dynamics A (5.72).

From the thesis: five nodes per axis, centres (-1.2, -0.5, 0, 0.5, 1.2) and widths 0.6 on both
inputs, Q = diag(7, 5). Not from the thesis, and why: the error gains are this lab's (kp 25,
kv 9; the thesis's kp 5 tracks far softer), the network's inputs are the errors scaled to its
centres (1 = 5 cm, 0.25 m/s), the weights start at zero (the thesis's ones(5,1) would begin with
a 1-2 m/s^2 bias), and gamma is 4 (the thesis's 1e-4 is for its own units and adapts over
minutes here); the weights are bounded (a projection the Lyapunov argument allows).
"""

from __future__ import annotations

import numpy as np

from megafc.lab.controllers.base import Setpoint, State, ThrustModel, setpoint_from_accel
from megafc.lab.trajectory import Ref

CENTRES = np.array([-1.2, -0.5, 0.0, 0.5, 1.2])
WIDTH = 0.6


def lyapunov_2x2(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """P = P^T with A^T P + P A = -Q, for a 2x2 A (solved as a 3-unknown linear system)."""
    # Unknowns p11, p12, p22.
    a11, a12, a21, a22 = a[0, 0], a[0, 1], a[1, 0], a[1, 1]
    m = np.array([[2 * a11, 2 * a21, 0.0],
                  [a12, a11 + a22, a21],
                  [0.0, 2 * a12, 2 * a22]])
    p11, p12, p22 = np.linalg.solve(m, -np.array([q[0, 0], q[0, 1], q[1, 1]]))
    return np.array([[p11, p12], [p12, p22]])


class Rbfnn:
    name = "rbfnn"

    def __init__(self, model: ThrustModel, kp: float = 25.0, kv: float = 9.0,
                 gamma: float = 4.0, rate_hz: float = 100.0, e_scale: float = 0.05,
                 de_scale: float = 0.25, w_max: float = 6.0) -> None:
        self.model = model
        self.rate_hz = rate_hz
        self.kp, self.kv = kp, kv
        self.gamma = gamma
        self.scale = np.array([e_scale, de_scale])
        self.w_max = w_max
        a = np.array([[0.0, 1.0], [-kp, -kv]])
        self.p = lyapunov_2x2(a, np.diag([7.0, 5.0]))
        self.reset()

    def reset(self) -> None:
        self.w = np.zeros((3, CENTRES.size))

    def hidden(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        """h_j per axis (3 x 5): Gaussian of the distance of (e, de), scaled, to each centre."""
        x = np.stack([e / self.scale[0], de / self.scale[1]], axis=1)  # 3 x 2
        d2 = ((x[:, None, :] - CENTRES[None, :, None]) ** 2).sum(axis=2)  # 3 x 5
        return np.exp(-d2 / (2.0 * WIDTH**2))

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        e = state.p - ref.p
        de = state.v - ref.v
        h = self.hidden(e, de)
        d_hat = (self.w * h).sum(axis=1)
        # E^T P B per axis: the second column of P against (e, de).
        s = self.p[0, 1] * e + self.p[1, 1] * de
        self.w = np.clip(self.w + self.gamma * h * s[:, None] * dt, -self.w_max, self.w_max)
        acc = ref.a - self.kv * de - self.kp * e - d_hat
        return setpoint_from_accel(acc, ref.yaw, self.model)
