"""Battery sag and drain, ESC pulse map, presets."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from megafc.plant import (
    PRESETS,
    Battery,
    DisturbanceConfig,
    Quadrotor,
    SensorConfig,
    cell_ocv,
    esc_speed_command,
    esc_throttle,
    get_preset,
    hover_pulse,
    terminal_voltage,
)


def test_ocv_curve_is_monotonic_full_to_empty() -> None:
    socs = np.linspace(0.0, 1.0, 101)
    volts = [cell_ocv(s) for s in socs]
    assert volts[0] == pytest.approx(3.3) and volts[-1] == pytest.approx(4.2)
    assert all(b > a for a, b in itertools.pairwise(volts))


def test_terminal_voltage_obeys_ohm() -> None:
    volt, cur = terminal_voltage(12.0, 0.05, 200.0, 0.3)
    assert volt == pytest.approx(12.0 - 0.05 * cur)
    assert cur == pytest.approx(0.3 + 200.0 / volt)


def test_voltage_sags_under_load_and_drains_with_time() -> None:
    v = get_preset("q450")
    plant = Quadrotor(v, np.random.default_rng(0), DisturbanceConfig.none(),
                      SensorConfig.ideal())
    plant.advance((1100.0,) * 4, 1000)  # idle on the ground
    v_idle, i_idle = plant.battery_voltage, plant.battery_current
    plant.advance((1450.0,) * 4, 1000)  # heavy load, still on the ground
    v_load, i_load = plant.battery_voltage, plant.battery_current
    assert i_load > 5.0 * i_idle and v_load < v_idle - 0.2
    # (the emf is refreshed every 0.1 s, so allow the drain of one refresh interval)
    assert v_load == pytest.approx(plant.battery.emf - v.r_internal * i_load, abs=2e-3)
    used0, t0 = plant.charge_used_mah, plant.time
    plant.advance((1450.0,) * 4, 5000)
    assert plant.charge_used_mah - used0 == pytest.approx(i_load * (plant.time - t0) / 3.6,
                                                          rel=0.02)


def test_voltage_falls_with_charge_used() -> None:
    v = get_preset("q450")
    readings = []
    for used in (0.0, 0.5 * v.capacity_mah, 0.9 * v.capacity_mah):
        plant = Quadrotor(v, np.random.default_rng(0), DisturbanceConfig.none())
        plant.battery.set_charge_used(used)
        plant.advance((1400.0,) * 4, 500)
        readings.append(plant.battery_voltage)
    assert readings[0] > readings[1] + 0.5 > readings[2] + 0.5


def test_emf_follows_charge_while_flying() -> None:
    bat = Battery(3, 1000.0, 0.05, 0.0)
    e0 = bat.emf
    for _ in range(600):
        bat.update(150.0, 1.0)  # ~12 A for 10 minutes: more than the pack holds
        bat.refresh_emf()
    assert bat.soc < 0.0 and bat.emf == pytest.approx(3 * 3.3) and e0 == pytest.approx(12.6)


def test_esc_map_stop_idle_scale_and_voltage() -> None:
    v = get_preset("q450")
    assert esc_throttle(1000.0, v) == 0.0 and esc_throttle(1049.0, v) == 0.0
    assert esc_throttle(float("nan"), v) == 0.0
    assert esc_throttle(1100.0, v) == pytest.approx(0.1)
    assert esc_throttle(2300.0, v) == 1.0
    assert esc_speed_command(1500.0, 12.0, v) == pytest.approx(0.5 * v.esc_speed_per_volt * 12)
    ratio = esc_speed_command(1500.0, 11.0, v) / esc_speed_command(1500.0, 12.0, v)
    assert ratio == pytest.approx(11.0 / 12.0)


def test_low_battery_needs_more_throttle_to_hover() -> None:
    for v in PRESETS.values():
        assert 1450.0 < hover_pulse(v, 1.0) < 1550.0
        assert hover_pulse(v, 0.2) > hover_pulse(v, 1.0) + 30.0


def test_presets_and_errors() -> None:
    t = get_preset("thesis")
    assert (t.mass, t.arm_length, t.ixx, t.iyy, t.izz) == (1.0, 0.2, 0.008, 0.008, 0.015)
    assert get_preset("q450").mass == pytest.approx(1.2)
    assert get_preset("q450", "plus").frame == "plus"
    assert get_preset("q450").tau_up < get_preset("q450").tau_down
    with pytest.raises(ValueError, match="known presets: q450, thesis"):
        get_preset("x500")
    with pytest.raises(ValueError, match="frame"):
        get_preset("q450", "hexa")
