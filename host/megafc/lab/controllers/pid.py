"""Cascaded PID with acceleration feed-forward (thesis ch. 3 and 5's PID outer loop).

Position error -> desired acceleration: a = a_ref + Kp e + Ki int(e) + Kd (v_ref - v), per axis;
then the attitude and thrust that give it. Gains from a second-order target per axis,
natural frequency wn and damping zeta (Kp = wn^2, Kd = 2 zeta wn), with the integrator at
wn / 4 of the proportional action, so the outer loop stays a decade below the firmware's
attitude loop (10 deg step rise ~0.1 s).
"""

from __future__ import annotations

import numpy as np

from megafc.lab.controllers.base import Setpoint, State, ThrustModel, setpoint_from_accel
from megafc.lab.trajectory import Ref


class Pid:
    name = "pid"

    def __init__(self, model: ThrustModel, wn: float = 5.0, zeta: float = 0.9,
                 wn_z: float = 5.0, rate_hz: float = 100.0, i_max: float = 2.0,
                 lead: float = 0.0) -> None:
        self.model = model
        self.lead = lead  # s: acceleration asked this much early (the attitude loop's lag)
        self.rate_hz = rate_hz
        self.kp = np.array([wn * wn, wn * wn, wn_z * wn_z])
        self.kd = np.array([2 * zeta * wn, 2 * zeta * wn, 2 * zeta * wn_z])
        self.ki = self.kp * np.array([wn, wn, wn_z]) / 4.0
        self.i_max = i_max  # m s, per axis
        self.reset()

    def reset(self) -> None:
        self.integ = np.zeros(3)

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        e = ref.p - state.p
        self.integ = np.clip(self.integ + e * dt, -self.i_max, self.i_max)
        acc = (ref.a + self.lead * ref.j + self.kp * e + self.ki * self.integ
               + self.kd * (ref.v - state.v))
        return setpoint_from_accel(acc, ref.yaw, self.model)
