"""Decentralised fuzzy logic control (thesis ch. 5.3's FLC comparison), one controller per axis.

Inputs: the position error e and its rate de (reference minus vehicle), each normalised by a
scale and described by five triangular sets (NB NS ZE PS PB); a 5 x 5 rule table of the usual
diagonal PD shape gives a singleton output per rule (Sugeno, weighted average), scaled to an
acceleration and added to the reference's feed-forward. A slow integral removes the steady part
a PD-like fuzzy surface leaves (wind, thrust-model error). Table-driven: no fuzzy library beats
25 rules and 10 triangles.
"""

from __future__ import annotations

import numpy as np

from megafc.lab.controllers.base import Setpoint, State, ThrustModel, setpoint_from_accel
from megafc.lab.trajectory import Ref

PEAKS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
# Rows: e from NB to PB; columns: de from NB to PB; outputs in units of the output scale.
RULES = np.array([[-1.0, -1.0, -0.67, -0.33, 0.0],
                  [-1.0, -0.67, -0.33, 0.0, 0.33],
                  [-0.67, -0.33, 0.0, 0.33, 0.67],
                  [-0.33, 0.0, 0.33, 0.67, 1.0],
                  [0.0, 0.33, 0.67, 1.0, 1.0]])


def memberships(x: np.ndarray) -> np.ndarray:
    """Degrees (n x 5) of the triangular sets for inputs already clipped to [-1, 1]."""
    d = np.abs(x[:, None] - PEAKS[None, :]) / 0.5
    return np.clip(1.0 - d, 0.0, 1.0)


class Flc:
    name = "flc"

    def __init__(self, model: ThrustModel, e_scale: float = 0.4, de_scale: float = 1.6,
                 out_scale: float = 14.0, ki: float = 8.0, rate_hz: float = 100.0) -> None:
        self.model = model
        self.rate_hz = rate_hz
        self.e_scale, self.de_scale, self.out_scale = e_scale, de_scale, out_scale
        self.ki = ki
        self.reset()

    def reset(self) -> None:
        self.integ = np.zeros(3)

    def surface(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        """The fuzzy output in [-1, 1] per axis."""
        me = memberships(np.clip(e / self.e_scale, -1.0, 1.0))
        mde = memberships(np.clip(de / self.de_scale, -1.0, 1.0))
        w = me[:, :, None] * mde[:, None, :]  # n x 5 x 5 rule strengths (product)
        return (w * RULES).sum(axis=(1, 2)) / np.maximum(w.sum(axis=(1, 2)), 1e-12)

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        e = ref.p - state.p
        de = ref.v - state.v
        self.integ = np.clip(self.integ + e * dt, -0.5, 0.5)
        acc = ref.a + self.out_scale * self.surface(e, de) + self.ki * self.integ
        return setpoint_from_accel(acc, ref.yaw, self.model)
