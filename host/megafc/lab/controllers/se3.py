"""The geometric (SE(3)) tracking controller of Lee, Leok and McClamroch, outer part.

The desired force f = m (a_ref + Kx ex + Kv ev + Ki int(ex) - g e3) sets the desired body z
axis; the collective thrust is f projected on the *current* body axis (f . R e3), which keeps
the vertical response honest while the attitude is still turning. The attitude part of the
original controller is the firmware's own loop here. Gains per unit mass, at the stiffness of
the lab's PID (wn 5 rad/s); the difference from PID is the thrust projection.
"""

from __future__ import annotations

import numpy as np

from megafc.lab.controllers.base import (
    Setpoint,
    State,
    ThrustModel,
    body_z_axis,
    setpoint_from_accel,
)
from megafc.lab.trajectory import Ref


class Se3:
    name = "se3"

    def __init__(self, model: ThrustModel, kx: float = 25.0, kv: float = 9.0, ki: float = 6.0,
                 kz: float = 25.0, kvz: float = 9.0, rate_hz: float = 100.0,
                 lead: float = 0.08) -> None:
        self.model = model
        self.lead = lead  # s: acceleration asked this much early (the attitude loop's lag)
        self.rate_hz = rate_hz
        self.kx = np.array([kx, kx, kz])
        self.kv = np.array([kv, kv, kvz])
        self.ki = np.array([ki, ki, ki])
        self.reset()

    def reset(self) -> None:
        self.integ = np.zeros(3)

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint:
        e = ref.p - state.p
        self.integ = np.clip(self.integ + e * dt, -1.0, 1.0)
        acc = (ref.a + self.lead * ref.j + self.kx * e + self.kv * (ref.v - state.v)
               + self.ki * self.integ)
        return setpoint_from_accel(acc, ref.yaw, self.model,
                                   body_z=body_z_axis(state.roll, state.pitch, state.yaw))
