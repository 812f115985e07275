"""One seeded generator drives all randomness: same seed, same flight."""

from __future__ import annotations

import numpy as np
import pytest

from megafc.plant import Quadrotor, get_preset


def fly(seed: int, read_every: int = 4) -> tuple[list[tuple[float, ...]], list[bytes]]:
    plant = Quadrotor(get_preset("q450"), np.random.default_rng(seed))
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -20.0), rotor_speeds=(w,) * 4)
    pulse = plant.hover_pulse_us()
    states, reads = [], []
    for i in range(1500):
        plant.step((pulse,) * 4)
        if i % read_every == 0:
            mpu, mag, adc = plant.sensor_bytes()
            reads.append(mpu + mag + adc.to_bytes(2, "little"))
        if i % 100 == 0:
            states.append(plant.state)
    states.append(plant.state)
    return states, reads


def test_same_seed_identical_run() -> None:
    assert fly(7) == fly(7)


def test_different_seed_different_run() -> None:
    s7, r7 = fly(7)
    s8, r8 = fly(8)
    assert s7[-1] != s8[-1] and r7 != r8


def test_gusts_move_the_vehicle() -> None:
    states, _ = fly(7)
    x, y = states[-1][0], states[-1][1]
    assert abs(x) + abs(y) > 1e-3


def test_reading_sensors_more_often_does_not_change_the_flight() -> None:
    assert fly(7, read_every=4)[0] == fly(7, read_every=1)[0]


def test_advance_n_equals_n_steps() -> None:
    a = Quadrotor(get_preset("thesis"), np.random.default_rng(5))
    b = Quadrotor(get_preset("thesis"), np.random.default_rng(5))
    for plant in (a, b):
        w = plant.hover_rotor_speed()
        plant.set_state(pos=(0.0, 0.0, -5.0), rotor_speeds=(w,) * 4)
    pulses = (1510.0, 1490.0, 1505.0, 1495.0)
    for _ in range(100):
        a.advance(pulses, 4)
        for _ in range(4):
            b.step(pulses)
    assert a.state == b.state and a.time == b.time
    assert a.battery_voltage == b.battery_voltage


def test_gusts_are_low_rate_continuous_and_scaled() -> None:
    plant = Quadrotor(get_preset("q450"), np.random.default_rng(11))
    sigma = plant.disturbance.gust_sigma_xy
    period = round(plant.disturbance.gust_period / plant.dt)
    samples, prev, max_jump = [], plant.gust_force, 0.0
    for _ in range(400):  # on the ground: cheap, the gust process runs regardless
        for _ in range(period):
            plant.advance((1000.0,) * 4, 1)
            f = plant.gust_force
            max_jump = max(max_jump, abs(f[0] - prev[0]))
            prev = f
        samples.append(f[0])
    assert np.std(samples) == pytest.approx(sigma, rel=0.2)
    assert max_jump < 0.05 * sigma  # no steps: interpolated between targets
