"""Rigid-body physics of the plant against closed-form results and conventions.md signs."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from megafc.plant import DisturbanceConfig, Quadrotor, SensorConfig, Vehicle, get_preset
from megafc.plant.rigid_body import rotation_matrix

G = 9.80665


def quiet_plant(vehicle: Vehicle) -> Quadrotor:
    return Quadrotor(vehicle, np.random.default_rng(0), DisturbanceConfig.none(),
                     SensorConfig.ideal())


def no_drag(name: str = "q450", frame: str = "x") -> Vehicle:
    return replace(get_preset(name, frame), linear_drag=0.0)


def test_free_fall_matches_half_g_t_squared() -> None:
    plant = quiet_plant(no_drag())
    plant.set_state(pos=(1.0, 2.0, -100.0))
    for _ in range(2000):
        plant.step((1000.0,) * 4)
    assert plant.time == pytest.approx(2.0)
    assert plant.pos[2] == pytest.approx(-100.0 + 0.5 * G * 2.0**2, abs=1e-9)
    assert plant.vel[2] == pytest.approx(G * 2.0, abs=1e-9)
    assert plant.pos[:2] == (1.0, 2.0)


def test_linear_drag_gives_terminal_velocity() -> None:
    v = get_preset("q450")
    plant = quiet_plant(v)
    plant.set_state(pos=(0.0, 0.0, -5000.0))
    plant.command_rotor_speeds((0.0,) * 4, 60000)
    assert not plant.crashed
    assert plant.vel[2] == pytest.approx(v.mass * G / v.linear_drag, rel=1e-3)


@pytest.mark.parametrize("name", ["thesis", "q450"])
def test_hover_speed_holds_altitude(name: str) -> None:
    plant = quiet_plant(get_preset(name))
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -10.0), rotor_speeds=(w, w, w, w))
    plant.command_rotor_speeds((w, w, w, w), 5000)
    assert plant.pos[2] == pytest.approx(-10.0, abs=1e-6)
    assert max(abs(a) for a in plant.euler + plant.rates) < 1e-12


@pytest.mark.parametrize("name", ["thesis", "q450"])
def test_hover_pulse_holds_altitude_through_esc_and_battery(name: str) -> None:
    plant = quiet_plant(get_preset(name))
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -10.0), rotor_speeds=(w, w, w, w))
    pulse = plant.hover_pulse_us()
    assert 1450.0 < pulse < 1550.0  # hover near mid throttle on a full pack
    plant.advance((pulse,) * 4, 3000)
    assert abs(plant.vel[2]) < 0.05
    assert plant.pos[2] == pytest.approx(-10.0, abs=0.05)


@pytest.mark.parametrize("frame, ccw", [("x", (0, 2)), ("plus", (1, 3))])
def test_speeding_up_ccw_pair_yaws_positive_only(frame: str, ccw: tuple[int, int]) -> None:
    v = no_drag(frame=frame)
    plant = quiet_plant(v)
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -50.0), rotor_speeds=(w, w, w, w))
    fast = w + 40.0
    cmd = [w] * 4
    for i in ccw:
        cmd[i] = fast
    plant.command_rotor_speeds(cmd, 300)  # rotors settle (10 tau_up)
    r0, t0 = plant.rates[2], plant.time
    plant.command_rotor_speeds(cmd, 200)
    assert plant.rates[2] > r0 > 0.0
    # Settled rotors: r' = 2 d (fast^2 - w^2) / Izz.
    expected = 2.0 * v.drag_coeff * (fast**2 - w**2) / v.izz
    assert (plant.rates[2] - r0) / (plant.time - t0) == pytest.approx(expected, rel=1e-3)
    roll, pitch, _ = plant.euler
    assert max(abs(roll), abs(pitch), abs(plant.rates[0]), abs(plant.rates[1])) < 1e-9


def _mixer(frame: str, axis: str, amount: float) -> list[float]:
    """The conventions.md mixer with only one axis commanded (T = 1500)."""
    r = amount if axis == "roll" else 0.0
    p = amount if axis == "pitch" else 0.0
    y = amount if axis == "yaw" else 0.0
    if frame == "x":
        return [1500 - r + p + y, 1500 - r - p - y, 1500 + r - p + y, 1500 + r + p - y]
    return [1500 + p - y, 1500 - r + y, 1500 - p - y, 1500 + r + y]


@pytest.mark.parametrize("frame", ["x", "plus"])
@pytest.mark.parametrize("axis, index", [("roll", 0), ("pitch", 1), ("yaw", 2)])
def test_mixer_signs_match_conventions(frame: str, axis: str, index: int) -> None:
    plant = quiet_plant(no_drag(frame=frame))
    plant.set_state(pos=(0.0, 0.0, -50.0))
    plant.advance(_mixer(frame, axis, 0.0), 500)  # spin up symmetrically
    plant.advance(_mixer(frame, axis, 40.0), 100)
    rates = plant.rates
    assert rates[index] > 0.05 if axis != "yaw" else rates[index] > 0.005
    # X: the other axes cancel exactly; '+': pitch/roll pairs share a spin direction, so the
    # delta^2 drag term and unequal up/down lag leave a small, real yaw coupling.
    others = [abs(rates[i]) for i in range(3) if i != index]
    assert max(others) < (1e-9 if frame == "x" else 1e-2) * abs(rates[index])
    assert plant.euler[index] > 0.0


def test_roll_rate_follows_first_order_rotor_integrator() -> None:
    """M3 + M4 (left side) step up by delta from hover: exact p(t) for first-order rotors."""
    v = no_drag()
    plant = quiet_plant(v)
    w = plant.hover_rotor_speed()
    delta, tau = 20.0, v.tau_up
    plant.set_state(pos=(0.0, 0.0, -50.0), rotor_speeds=(w, w, w, w))
    k = 2.0 * math.sqrt(0.5) * v.arm_length * v.thrust_coeff / v.ixx
    for t_end in (0.02, 0.05, 0.1, 0.2):
        plant.command_rotor_speeds((w, w, w + delta, w + delta), round(t_end * 1000) -
                                   round(plant.time * 1000))
        t = plant.time
        e1 = 1.0 - math.exp(-t / tau)
        i1 = t - tau * e1
        i2 = t - 2.0 * tau * e1 + 0.5 * tau * (1.0 - math.exp(-2.0 * t / tau))
        expected = k * (2.0 * w * delta * i1 + delta**2 * i2)
        assert plant.rates[0] == pytest.approx(expected, rel=5e-3)
        assert abs(plant.rates[1]) < 1e-9 and abs(plant.rates[2]) < 1e-9


def test_roll_rate_constant_torque_is_pure_integrator() -> None:
    v = no_drag()
    plant = quiet_plant(v)
    w = plant.hover_rotor_speed()
    hi = w + 30.0
    plant.set_state(pos=(0.0, 0.0, -50.0), rotor_speeds=(w, w, hi, hi))
    plant.command_rotor_speeds((w, w, hi, hi), 150)
    alpha = 2.0 * math.sqrt(0.5) * v.arm_length * v.thrust_coeff * (hi**2 - w**2) / v.ixx
    assert plant.rates[0] == pytest.approx(alpha * 0.15, rel=1e-9)
    assert plant.euler[0] == pytest.approx(0.5 * alpha * 0.15**2, rel=1e-6)


def test_gyroscopic_term_sign() -> None:
    """CW rotors faster: h_z > 0 along +z_body; with pitch rate q > 0, p' = -h_z q / Ixx."""
    v = replace(no_drag(), drag_coeff=0.0)
    plant = quiet_plant(v)
    w = plant.hover_rotor_speed()
    speeds = (w - 50.0, w + 50.0, w - 50.0, w + 50.0)  # M2, M4 are CW in the X frame
    plant.set_state(pos=(0.0, 0.0, -50.0), rates=(0.0, 0.5, 0.0), rotor_speeds=speeds)
    assert plant.rotor_momentum_speed == pytest.approx(200.0)
    plant.command_rotor_speeds(speeds, 10)
    expected = -v.rotor_inertia * 200.0 * 0.5 / v.ixx * 0.01
    assert plant.rates[0] == pytest.approx(expected, rel=1e-3)


def test_angular_momentum_conserved_without_torque() -> None:
    """First-principles check of the Euler rates, inertia coupling and gyroscopic term:
    with no external torque R (I w + h_z e_z) is constant in the world frame."""
    v = replace(no_drag(), drag_coeff=0.0, ixx=0.011, iyy=0.014, izz=0.021)
    plant = quiet_plant(v)
    w = plant.hover_rotor_speed()
    speeds = (w - 60.0, w + 60.0, w - 60.0, w + 60.0)  # net spin, no thrust torque
    plant.set_state(pos=(0.0, 0.0, -500.0), euler=(0.1, -0.2, 0.3), rates=(0.4, -0.3, 0.6),
                    rotor_speeds=speeds)
    hz = v.rotor_inertia * plant.rotor_momentum_speed

    def world_momentum() -> np.ndarray:
        rm = np.array(rotation_matrix(*plant.euler))
        p, q, r = plant.rates
        return rm @ np.array([v.ixx * p, v.iyy * q, v.izz * r + hz])

    def energy() -> float:
        p, q, r = plant.rates
        return 0.5 * (v.ixx * p * p + v.iyy * q * q + v.izz * r * r)

    l0, e0 = world_momentum(), energy()
    plant.command_rotor_speeds(speeds, 3000)
    assert not plant.crashed
    assert np.allclose(world_momentum(), l0, rtol=0.0, atol=1e-9 * np.linalg.norm(l0))
    assert energy() == pytest.approx(e0, rel=1e-8)


def test_thrust_tilts_into_translation_with_conventions_signs() -> None:
    """Roll right (positive) accelerates east, pitch up (positive) accelerates south."""
    plant = quiet_plant(no_drag())
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -50.0), euler=(0.1, 0.0, 0.0), rotor_speeds=(w,) * 4)
    plant.command_rotor_speeds((w,) * 4, 100)
    assert plant.vel[1] > 0.0 and abs(plant.vel[0]) < 1e-12
    plant.set_state(pos=(0.0, 0.0, -50.0), euler=(0.0, 0.1, 0.0), rotor_speeds=(w,) * 4)
    plant.command_rotor_speeds((w,) * 4, 100)
    assert plant.vel[0] < 0.0 and abs(plant.vel[1]) < 1e-12


def test_rotor_lag_is_faster_up_than_down() -> None:
    v = get_preset("q450")
    plant = quiet_plant(v)
    plant.set_state(pos=(0.0, 0.0, -50.0), rotor_speeds=(500.0,) * 4)
    plant.command_rotor_speeds((600.0, 400.0, 500.0, 500.0), 10)
    up, down = plant.rotor_speeds[0] - 500.0, 500.0 - plant.rotor_speeds[1]
    assert up == pytest.approx(100.0 * (1.0 - math.exp(-0.01 / v.tau_up)), rel=1e-9)
    assert down == pytest.approx(100.0 * (1.0 - math.exp(-0.01 / v.tau_down)), rel=1e-9)
    assert up > down
