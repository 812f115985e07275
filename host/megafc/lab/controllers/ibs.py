"""Integral backstepping (thesis ch. 3.3, after Bouabdallah), on each translational axis.

z1 = p_ref - p, chi = int z1; virtual velocity v_d = c1 z1 + lam chi + v_ref; z2 = v_d - v;
a = a_ref + (1 - c1^2 + lam) z1 + (c1 + c2) z2 - c1 lam chi. With V = z1^2/2 + lam chi^2/2 +
z2^2/2 this makes dV/dt = -c1 z1^2 - c2 z2^2 for a double integrator. The force-to-attitude step
is the exact one of base.py; the firmware tracks the attitude.
"""

from __future__ import annotations

import numpy as np

from megafc.lab.controllers.base import Setpoint, State, ThrustModel, setpoint_from_accel
from megafc.lab.trajectory import Ref


class Ibs:
    name = "ibs"

    def __init__(self, model: ThrustModel, c1: float = 3.0, c2: float = 4.0, lam: float = 2.0,
                 rate_hz: float = 100.0, chi_max: float = 1.0) -> None:
        self.model = model
        self.rate_hz = rate_hz
        self.c1, self.c2, self.lam = c1, c2, lam
        self.chi_max = chi_max
        self.reset()

    def reset(self) -> None:
        self.chi = np.zeros(3)

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        c1, c2, lam = self.c1, self.c2, self.lam
        z1 = ref.p - state.p
        self.chi = np.clip(self.chi + z1 * dt, -self.chi_max, self.chi_max)
        z2 = c1 * z1 + lam * self.chi + ref.v - state.v
        acc = ref.a + (1.0 - c1 * c1 + lam) * z1 + (c1 + c2) * z2 - c1 * lam * self.chi
        return setpoint_from_accel(acc, ref.yaw, self.model)
