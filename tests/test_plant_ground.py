"""Ground contact: resting, lift-off, landing without bounce or slide, crashes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from megafc.plant import DisturbanceConfig, Quadrotor, SensorConfig, get_preset


def make(disturbance: DisturbanceConfig | None = None) -> Quadrotor:
    return Quadrotor(get_preset("q450"), np.random.default_rng(3),
                     disturbance or DisturbanceConfig.none(), SensorConfig.ideal())


def test_starts_resting_and_stays_at_idle_without_sinking() -> None:
    plant = make(DisturbanceConfig())  # gusts and actuator noise on
    assert plant.on_ground and plant.pos == (0.0, 0.0, 0.0)
    for pulse in (1000.0, 1100.0, 1450.0):  # disarmed, idle, just below hover
        plant.advance((pulse,) * 4, 2000)
        assert plant.on_ground and not plant.crashed
        assert plant.pos == (0.0, 0.0, 0.0) and plant.vel == (0.0, 0.0, 0.0)
        assert plant.euler[:2] == (0.0, 0.0)


def test_friction_holds_it_against_a_steady_push() -> None:
    plant = make(replace(DisturbanceConfig.none(), mean_force=(2.0, -1.0, 0.0)))
    plant.advance((1300.0,) * 4, 3000)
    assert plant.pos == (0.0, 0.0, 0.0)


def test_lifts_off_when_thrust_exceeds_weight() -> None:
    plant = make()
    plant.advance((1650.0,) * 4, 1500)
    assert not plant.on_ground and plant.altitude > 0.3 and plant.vel[2] < 0.0


def test_gentle_landing_settles_without_bounce_or_slide() -> None:
    plant = make()
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -2.0), vel=(1.0, 0.0, 0.5), rotor_speeds=(w,) * 4)
    slow = 0.97 * w  # sink slowly
    touched = None
    for i in range(6000):
        plant.command_rotor_speeds((slow,) * 4)
        if plant.on_ground and touched is None:
            touched = i
            x_touch = plant.pos[0]
        if touched is not None:
            assert plant.on_ground, "bounced off the ground"
    assert touched is not None and not plant.crashed
    assert plant.pos[2] == 0.0 and plant.vel == (0.0, 0.0, 0.0)
    assert plant.pos[0] == x_touch  # no sliding after touchdown


def test_hard_landing_is_a_crash_and_freezes() -> None:
    plant = make()
    plant.set_state(pos=(0.0, 0.0, -5.0))  # motors off: hits at ~9.9 m/s
    plant.advance((1000.0,) * 4, 2000)
    assert plant.crashed and "hard landing" in plant.crash_reason
    frozen = plant.state
    t = plant.time
    plant.advance((1900.0,) * 4, 500)
    assert plant.state == frozen and plant.rotor_speeds == (0.0,) * 4
    assert plant.time == pytest.approx(t + 0.5)


def test_touchdown_just_below_crash_speed_is_fine() -> None:
    plant = make()
    plant.set_state(pos=(0.0, 0.0, -0.01), vel=(0.0, 0.0, 1.8))
    plant.advance((1000.0,) * 4, 100)
    assert plant.on_ground and not plant.crashed


def test_tilt_beyond_limit_is_a_crash() -> None:
    plant = make()
    w = plant.hover_rotor_speed()
    plant.set_state(pos=(0.0, 0.0, -30.0), rates=(6.0, 0.0, 0.0), rotor_speeds=(w,) * 4)
    plant.command_rotor_speeds((w,) * 4, 400)
    assert plant.crashed and "tilt" in plant.crash_reason
    assert abs(plant.euler[0]) == pytest.approx(1.396, abs=0.01)  # stopped right at ~80 deg


def test_accelerometer_feels_the_stop_of_a_landing() -> None:
    """Integrated over a landing, the accelerometer's vertical reading gives the speed lost at
    the contact (as a board's does): an estimator that integrates it sees the vehicle stop."""
    plant = make()
    plant.set_state(pos=(0.0, 0.0, -0.05), vel=(0.0, 0.0, 0.6))
    g = plant.vehicle.gravity
    dv_seen, v_before = 0.0, 0.6
    for _ in range(60):  # 4 ms sensor reads, 240 ms
        plant.advance((1400.0,) * 4, 4)  # below hover: it lands and stays
        if not plant.on_ground:
            v_before = plant.vel[2]
        mpu, _, _ = plant.sensor_bytes(mag=False)
        az = int.from_bytes(mpu[4:6], "big", signed=True) / 4096.0 * g  # sensor z up (FLU)
        dv_seen += (az - g) * 0.004 if plant.on_ground else 0.0
    assert plant.on_ground and not plant.crashed
    assert dv_seen == pytest.approx(v_before, rel=0.1)
