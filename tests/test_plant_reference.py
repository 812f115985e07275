"""The plant's unrolled inner step against the reference models it is built from.

`Quadrotor._run` inlines the rotor and rigid-body arithmetic for speed, but takes the ESC map
(`esc_gain`), the battery sag (`Battery.update`) and the gusts (`Gust.advance`) from their own
modules. This test steps a second, plain implementation written from the reference functions
(`esc_speed_command`, `rotor_step_factors`, `Battery.update`, `Gust.advance`, `rk4_step`) with
actuator noise off and gusts on (same seed), and asks for agreement to 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from megafc.plant import Quadrotor, get_preset
from megafc.plant.battery import Battery
from megafc.plant.disturbance import DisturbanceConfig, Gust
from megafc.plant.esc import esc_speed_command, esc_throttle, rotor_step_factors
from megafc.plant.noise import child_generators
from megafc.plant.rigid_body import rk4_step
from megafc.plant.vehicle import motor_layout


class ReferencePlant:
    """One 1 ms step at a time, every model through its own function; airborne only."""

    def __init__(self, vehicle, seed: int, dist: DisturbanceConfig, dt: float = 0.001):
        self.v = v = vehicle
        self.dt = dt
        _, gust_rng, _ = child_generators(np.random.default_rng(seed), 3)
        self.gust = Gust(dist, gust_rng, dt)
        self.bat = Battery(v.cells, v.capacity_mah, v.r_internal, v.avionics_current)
        self.layout = motor_layout(v)
        self.w = [0.0] * 4
        self.s = None

    def step(self, pulses):
        v, dt = self.v, self.dt
        cmd = [esc_speed_command(p, self.bat.voltage, v) for p in pulses]
        means = []
        for i, c in enumerate(cmd):
            a, m = rotor_step_factors(v.tau_down if self.w[i] > c else v.tau_up, dt)
            means.append(c + (self.w[i] - c) * m)
            self.w[i] = c + (self.w[i] - c) * a
        power = sum(v.drag_coeff * m ** 3 for m in means) / v.drive_efficiency
        self.bat.update(power, dt)
        fx, fy, fz = self.gust.advance(1)[0] if self.gust.active else (0.0, 0.0, 0.0)
        sq = [m * m for m in means]
        lay = self.layout
        tp = sum(-lay[i][1] * v.thrust_coeff * sq[i] for i in range(4)) / v.ixx
        tq = sum(lay[i][0] * v.thrust_coeff * sq[i] for i in range(4)) / v.iyy
        tr = sum(-lay[i][2] * v.drag_coeff * sq[i] for i in range(4)) / v.izz
        gp = sum(-lay[i][2] * v.rotor_inertia * means[i] for i in range(4)) / v.ixx
        gq = sum(lay[i][2] * v.rotor_inertia * means[i] for i in range(4)) / v.iyy
        at = v.thrust_coeff * sum(sq) / v.mass
        k = ((v.iyy - v.izz) / v.ixx, (v.izz - v.ixx) / v.iyy, (v.ixx - v.iyy) / v.izz,
             v.linear_drag / v.mass)
        self.s = rk4_step(self.s, (at, fx / v.mass, fy / v.mass, v.gravity + fz / v.mass,
                                   tp, tq, tr, gp, gq), k, dt)


@pytest.mark.parametrize("preset", ["thesis", "q450"])
def test_unrolled_step_matches_reference_models(preset: str):
    vehicle = get_preset(preset)
    dist = DisturbanceConfig(actuator_noise=0.0, gust_sigma_xy=0.3, gust_sigma_z=0.1,
                             gust_period=0.05)
    plant = Quadrotor(vehicle, np.random.default_rng(7), disturbance=dist)
    ref = ReferencePlant(vehicle, 7, dist)
    w0 = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -20.0), rotor_speeds=(w0,) * 4)
    ref.s = plant.state
    ref.w = [w0] * 4
    hover = plant.hover_pulse_us()
    for tick in range(500):  # 2 s: pulses that move (up and down), stop, saturate, yaw
        base = hover + 80.0 * math.sin(0.05 * tick)
        d = 30.0 * math.sin(0.11 * tick)  # M1/M3 against M2/M4: yaw torque, no tilt
        pulses = [base + d, base - d, base + d, base - d]
        if 200 <= tick < 205:
            pulses = [1000.0] * 4  # below the ESC's stop threshold
        if 300 <= tick < 305:
            pulses = [2100.0] * 4  # beyond full throttle
        plant.advance(pulses, 4)
        for _ in range(4):
            ref.step(pulses)
        assert not plant.crashed and not plant.on_ground
    assert plant.state == pytest.approx(ref.s, abs=1e-12, rel=1e-12)
    assert plant.rotor_speeds == pytest.approx(ref.w, abs=1e-12, rel=1e-12)
    assert plant.battery.voltage == pytest.approx(ref.bat.voltage, abs=1e-12)
    assert plant.battery.charge_used_mah == pytest.approx(ref.bat.charge_used_mah, abs=1e-12)
    assert plant.battery.emf == pytest.approx(ref.bat.emf, abs=1e-12)
    assert plant.gust_force == pytest.approx(tuple(ref.gust.force), abs=1e-12)
    assert plant.battery.charge_used_mah > 1.0 and abs(plant.gust_force[0]) > 0.0


def test_esc_map_is_the_one_reference():
    v = get_preset("thesis")
    assert esc_throttle(float("nan"), v) == 0.0
    assert esc_speed_command(2500.0, 12.0, v) == pytest.approx(v.esc_speed_per_volt * 12.0)
    assert esc_speed_command(1000.0, 12.0, v) == 0.0
