"""Position feedback for lab controllers: plant truth, or a motion-capture system.

`mocap` (the default) is what a lab flies with: 100 Hz position and attitude with ~1 mm and
~0.2 deg noise, 10 ms latency; velocity is not measured but estimated, as mocap software does,
by a per-axis Kalman filter that is also run forward over the latency. The filter's model input
is the acceleration the controller last asked for (the lab computer knows what it commanded), so
its process noise only has to cover what the command does not explain (wind, thrust error, the
attitude loop's lag) and can be small: 0.5 m/s^2. Measured on the helix (tests/test_lab.py):
3.3 cm/s velocity RMS against 14 cm/s for differenced samples; a filter tuned for manoeuvres
without the input (4 m/s^2) gave 14 cm/s too, which a stiff position loop turns into tilt
jitter (PID at wn 5 rad/s on the helix in default gusts: 10-18 cm RMS with that filter, 1.0 cm
with this one).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np

from megafc.lab.controllers.base import State


class Truth:
    name = "truth"

    def __init__(self, rng: np.random.Generator) -> None:
        del rng

    def command(self, accel: np.ndarray) -> None:
        del accel

    def observe(self, t: float, st: Sequence[float]) -> None:
        p = np.array(st[0:3])
        self._s = State(t, p, np.array(st[3:6]), st[6], st[7], st[8], p, t)

    def state(self, t: float) -> State:
        return self._s


class Mocap:
    name = "mocap"

    def __init__(self, rng: np.random.Generator, rate_hz: float = 100.0, pos_sigma: float = 1e-3,
                 att_sigma: float = math.radians(0.2), latency: float = 0.010,
                 accel_sigma: float = 0.5) -> None:
        self.rng = rng
        self.period = 1.0 / rate_hz
        self.pos_sigma = pos_sigma
        self.att_sigma = att_sigma
        self.latency = latency
        self.q = accel_sigma**2  # process noise: white acceleration [m^2/s^4 per Hz]
        self._frames: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._next = 0.0
        self._x = np.zeros((3, 2))  # per axis: position, velocity
        self._P = np.tile(np.diag([1.0, 1.0]), (3, 1, 1))
        self._t_est = -1.0
        self._att = np.zeros(3)
        self._u = np.zeros(3)  # commanded acceleration, NED, gravity excluded
        self._raw: tuple[np.ndarray | None, float] = (None, 0.0)

    def command(self, accel: np.ndarray) -> None:
        """The acceleration the controller asked for from now on (the filter's model input)."""
        self._u = np.asarray(accel, float)

    def observe(self, t: float, st: Sequence[float]) -> None:
        """Plant truth at time t; a camera frame is taken every period, delivered late."""
        if t + 1e-9 >= self._next:
            self._next += self.period
            p = np.array(st[0:3]) + self.rng.normal(0.0, self.pos_sigma, 3)
            a = np.array(st[6:9]) + self.rng.normal(0.0, self.att_sigma, 3)
            self._frames.append((t + self.latency, p, a))
        while self._frames and self._frames[0][0] <= t + 1e-9:
            t_deliv, p, a = self._frames.popleft()
            self._update(t_deliv - self.latency, p)
            self._att = a
            self._raw = (p, t_deliv - self.latency)

    def _update(self, t_meas: float, p: np.ndarray) -> None:
        if self._t_est < 0.0:
            self._x[:, 0] = p
            self._t_est = t_meas
            return
        dt = t_meas - self._t_est
        self._t_est = t_meas
        F = np.array([[1.0, dt], [0.0, 1.0]])
        B = np.array([dt * dt / 2.0, dt])
        Q = self.q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        r = self.pos_sigma**2
        for i in range(3):
            x = F @ self._x[i] + B * self._u[i]
            P = F @ self._P[i] @ F.T + Q
            s = P[0, 0] + r
            k = P[:, 0] / s
            x = x + k * (p[i] - x[0])
            P = P - np.outer(k, P[0, :])
            self._x[i], self._P[i] = x, P

    def state(self, t: float) -> State:
        """The estimate run forward from the last (late) frame to now."""
        dt = max(t - self._t_est, 0.0)
        p = self._x[:, 0] + self._x[:, 1] * dt + self._u * (dt * dt / 2.0)
        return State(t, p, self._x[:, 1] + self._u * dt, float(self._att[0]), float(self._att[1]),
                     float(self._att[2]), self._raw[0], self._raw[1])


FEEDBACK = {"mocap": Mocap, "truth": Truth}
