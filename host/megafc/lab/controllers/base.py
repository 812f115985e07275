"""What every lab controller shares: its inputs, its output, and the thrust model.

A controller is a small object with `rate_hz`, `reset()` and `update(state, ref, dt) -> Setpoint`.
It computes a desired acceleration (or force) in NED; `setpoint_from_accel` turns that into the
attitude and collective thrust a multirotor needs for it (thrust along body -z), which is exactly
what SET_ATTITUDE_TARGET carries. The firmware's attitude loop then tracks the attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from megafc.lab.trajectory import Ref
from megafc.plant.vehicle import Vehicle

Vec = np.ndarray


@dataclass(frozen=True)
class State:
    """Feedback the controller gets: position/velocity (NED), attitude (ZYX Euler), time."""

    t: float
    p: Vec
    v: Vec
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    p_meas: Vec | None = None  # the newest raw position measurement (what the sensor said) ...
    t_meas: float = 0.0  # ... and when it was taken (estimators that want raw data use these)
    # The board's own acceleration measurement, NED without gravity [m/s^2] (the IMU's specific
    # force rotated by the firmware's attitude estimate), averaged over the interval that ends
    # at t_acc; None where the feedback has no IMU stream.
    a_meas: Vec | None = None
    t_acc: float = 0.0


@dataclass(frozen=True)
class Setpoint:
    q: tuple[float, float, float, float]  # w, x, y, z; body -> NED
    thrust: float  # 0..1, the firmware's throttle fraction (1000 + 1000 * thrust us)
    roll: float
    pitch: float
    yaw: float
    saturated: bool = False  # thrust or tilt was clipped
    accel: tuple[float, float, float] = (0.0, 0.0, 0.0)  # NED acceleration asked for [m/s^2]


@dataclass(frozen=True)
class ThrustModel:
    """Collective thrust [N] <-> the firmware's throttle fraction, from the vehicle preset.

    Rotor speed is linear in throttle fraction at a given voltage (the plant's ESC map, which the
    firmware's battery compensation holds at BAT_V_REF), thrust is b Omega^2 per rotor: so the
    fraction goes as the square root of thrust.
    """

    mass: float
    gravity: float
    hover_fraction: float
    max_tilt: float = math.radians(30.0)  # the firmware's OFFB_MAX_TILT default
    max_fraction: float = 0.7  # THR_MAX 1700 us

    @classmethod
    def of(cls, vehicle: Vehicle, v_ref: float = 12.4) -> ThrustModel:
        omega_hover = math.sqrt(vehicle.mass * vehicle.gravity / (4.0 * vehicle.thrust_coeff))
        u = omega_hover / (vehicle.esc_speed_per_volt * v_ref)
        return cls(vehicle.mass, vehicle.gravity, u)

    def fraction(self, thrust_n: float) -> float:
        return self.hover_fraction * math.sqrt(max(thrust_n, 0.0) / (self.mass * self.gravity))

    def max_thrust(self) -> float:
        """The thrust [N] at THR_MAX (the inverse of `fraction`)."""
        return self.mass * self.gravity * (self.max_fraction / self.hover_fraction) ** 2


class Controller(Protocol):
    name: str
    rate_hz: float

    def reset(self) -> None: ...

    def update(self, state: State, ref: Ref, dt: float) -> Setpoint: ...


def euler_to_quat(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def setpoint_from_accel(acc: Vec, yaw: float, model: ThrustModel,
                        body_z: Vec | None = None) -> Setpoint:
    """Attitude + thrust that produce the NED acceleration `acc` with heading `yaw`.

    m a = m g e3 + R (-T e3)  =>  the force the rotors must give is f = m (a - g e3); the body z
    axis points along -f and T = |f| (or, with `body_z` given, the projection of f on the current
    body -z axis, as the geometric controller does). The tilt is limited to the firmware's
    offboard clamp by shortening the horizontal part, so altitude keeps priority.
    """
    # Plain floats: on 3-vectors numpy's call overhead is most of the cost, and this runs at
    # every controller step.
    m, g = model.mass, model.gravity
    fx, fy, fz = (m * float(acc[0]), m * float(acc[1]), m * (float(acc[2]) - g))
    saturated = False
    if fz > -0.1 * m * g:  # never ask for less than 10 % of the weight upwards
        fz = -0.1 * m * g
        saturated = True
    horiz = math.hypot(fx, fy)
    lim = -fz * math.tan(model.max_tilt)
    if horiz > lim:
        fx *= lim / horiz
        fy *= lim / horiz
        saturated = True
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    t_max = model.max_thrust()
    if body_z is None and fn > t_max:
        # Past THR_MAX the vertical part keeps priority again: the horizontal part is what is
        # given up, so the force (and the acceleration reported below, which estimators take
        # as their model input) is one the clipped throttle can give.
        saturated = True
        if -fz >= t_max:
            fx = fy = 0.0
            fz = -t_max
        else:
            keep = math.sqrt(t_max * t_max - fz * fz) / math.hypot(fx, fy)
            fx *= keep
            fy *= keep
        fn = t_max
    b3x, b3y, b3z = -fx / fn, -fy / fn, -fz / fn
    cy, sy = math.cos(yaw), math.sin(yaw)
    # b2 = b3 x b1c (b1c = (cos yaw, sin yaw, 0)), normalised; b1 = b2 x b3
    b2x, b2y, b2z = -b3z * sy, b3z * cy, b3x * sy - b3y * cy
    n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
    b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
    b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
    # R = [b1 b2 b3] (body -> NED); ZYX Euler angles from it.
    pitch = -math.asin(max(-1.0, min(1.0, b1z)))
    roll = math.atan2(b2z, b3z)
    yaw_out = math.atan2(b1y, b1x)
    if body_z is None:
        thrust_n = fn
    else:
        thrust_n = max(-(fx * float(body_z[0]) + fy * float(body_z[1]) + fz * float(body_z[2])),
                       0.0)
    frac = model.fraction(thrust_n)
    if frac > model.max_fraction:
        frac = model.max_fraction
        saturated = True
    # what the clipped force gives
    return Setpoint(euler_to_quat(roll, pitch, yaw_out), frac, roll, pitch, yaw_out, saturated,
                    (fx / m, fy / m, fz / m + g))


def body_z_axis(roll: float, pitch: float, yaw: float) -> Vec:
    """The body +z axis (down through the frame) in NED for ZYX Euler angles."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr])
