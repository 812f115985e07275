"""Disturbances (thesis ch. 3): low-rate Gaussian gusts on position, high-rate actuator noise.

Gusts are a world-frame force: a new Gaussian target every ``gust_period`` seconds per axis,
reached by linear interpolation, so the force is continuous (a step force would kick the
attitude loop in a way wind does not). Actuator noise is white Gaussian on each rotor's
commanded speed every plant step; the rotor lag filters it the way a real ESC/motor does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .noise import NormalPool


@dataclass(frozen=True)
class DisturbanceConfig:
    gust_sigma_xy: float = 0.15  # N, ~1.3% of a 1.2 kg weight: a light breeze's gustiness
    gust_sigma_z: float = 0.05  # N
    gust_period: float = 0.5  # s between new gust targets ("low feeding rate")
    mean_force: tuple[float, float, float] = (0.0, 0.0, 0.0)  # N, steady wind push, NED
    # rad/s, white per rotor per plant step; through the ~20 ms rotor lag at 1 kHz this is
    # ~1.7 rad/s of speed jitter (0.3% of hover speed, ~0.6% thrust).
    actuator_noise: float = 10.0

    @classmethod
    def none(cls) -> DisturbanceConfig:
        """No gusts, no actuator noise: deterministic physics for tests."""
        return cls(gust_sigma_xy=0.0, gust_sigma_z=0.0, actuator_noise=0.0)


class Gust:
    """Piecewise-linear random force; ``retarget`` is called when a segment ends."""

    def __init__(self, cfg: DisturbanceConfig, rng: np.random.Generator, dt: float) -> None:
        self._cfg = cfg
        self._pool = NormalPool(rng, batch=300)
        self.steps_per_segment = max(1, round(cfg.gust_period / dt))
        self.force = list(cfg.mean_force)
        self.slope = [0.0, 0.0, 0.0]  # N per step
        self._left = self.steps_per_segment  # steps to the end of this segment
        self.active = cfg.gust_sigma_xy > 0.0 or cfg.gust_sigma_z > 0.0
        if self.active:
            self.retarget()

    def advance(self, n: int) -> list[tuple[float, float, float]]:
        """The force [N] of each of the next ``n`` steps (it moves along the slope, a new
        target at the end of every segment); the plant asks once per firmware tick."""
        fx, fy, fz = self.force
        sx, sy, sz = self.slope
        left = self._left
        out = []
        for _ in range(n):
            fx += sx
            fy += sy
            fz += sz
            out.append((fx, fy, fz))
            left -= 1
            if left == 0:
                self.force = [fx, fy, fz]
                self.retarget()
                sx, sy, sz = self.slope
                left = self.steps_per_segment
        self.force = [fx, fy, fz]
        self._left = left
        return out

    def retarget(self) -> None:
        """Draw the next target and set the per-step slope that reaches it."""
        c = self._cfg
        nx, ny, nz = self._pool.take(3)
        target = (c.mean_force[0] + c.gust_sigma_xy * nx,
                  c.mean_force[1] + c.gust_sigma_xy * ny,
                  c.mean_force[2] + c.gust_sigma_z * nz)
        n = self.steps_per_segment
        self.slope = [(t - f) / n for t, f in zip(target, self.force, strict=True)]
