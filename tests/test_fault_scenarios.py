"""The fault scenarios in SIL, on both presets, with the safety issue's goals asserted.

Every scenario ends disarmed on the ground without a crash, except imu-fail and motor-fail,
which end disarmed without climbing more than 0.5 m above the altitude of the fault. Failsafe
landings touch down at <= 1.0 m/s (1.5 m, 10 m, and at 30 % charge) and stop the motors
<= 1.5 s after touchdown; receiver loss is detected <= 250 ms; low battery is acted on <= 2 s
after the firmware's filtered voltage crosses BAT_CRIT; the firmware refuses what it must refuse.

Each flight runs once per module (a cache) and several tests read its report.
"""

from __future__ import annotations

from typing import Any

import pytest

from megafc.scenario.runner import RunConfig, run
from megafc.sil.backend import SilBackend

PRESETS = ("thesis", "q450")
SEED = 3
LAND_SAFELY = ("rx-loss", "rx-loss-high", "rx-loss-offboard", "imu-intermittent", "imu-frozen",
               "low-battery", "sense-lead", "stick-glitch", "gcs-disarm", "peer-takeover")
NO_FLYAWAY = ("imu-fail", "motor-fail")
FAILSAFE_LANDINGS = (("rx-loss", None), ("rx-loss-high", None), ("rx-loss", 0.3))
RX_LOSS = ("rx-loss", "rx-loss-high", "rx-loss-offboard")

_flights: dict[tuple[str, str, float | None], dict[str, Any]] = {}


def flight(scenario: str, preset: str, soc: float | None = None) -> dict[str, Any]:
    key = (scenario, preset, soc)
    if key not in _flights:
        cfg = RunConfig(scenario=scenario, preset=preset, seed=SEED, soc=soc)
        _flights[key] = run(cfg, SilBackend()).report
    return _flights[key]


def fault(rep: dict[str, Any], name: str | None = None) -> dict[str, Any]:
    faults = rep["faults"]
    rec = faults[0] if name is None else next(f for f in faults if f["fault"] == name)
    assert rec["injected_s"] is not None, f"{rep['scenario']}: the fault was never injected"
    return rec


def story(rep: dict[str, Any]) -> str:
    """What happened, for the assertion message."""
    f = rep["faults"]
    return (f"{rep['scenario']}/{rep['preset']}: final {rep['final_state']!r}, touchdown "
            f"{rep['touchdown_speed_mps']} m/s, firmware: "
            + " | ".join(x["action"] for x in f))


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("scenario", LAND_SAFELY)
def test_ends_disarmed_on_the_ground_without_crash(scenario: str, preset: str) -> None:
    rep = flight(scenario, preset)
    fault(rep)
    assert not rep["crashed"], story(rep)
    assert rep["final_state"] == "disarmed on the ground", story(rep)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("scenario", NO_FLYAWAY)
def test_ends_disarmed_without_flyaway(scenario: str, preset: str) -> None:
    rep = flight(scenario, preset)
    fault(rep)
    assert not rep["armed_at_end"], story(rep)
    assert rep["max_alt_above_injection_m"] <= 0.5, story(rep)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize(("scenario", "soc"), FAILSAFE_LANDINGS)
def test_failsafe_touchdown_soft_and_motors_stop(scenario: str, soc: float | None,
                                                 preset: str) -> None:
    rep = flight(scenario, preset, soc)
    fault(rep)
    assert rep["touchdown_speed_mps"] is not None, story(rep)
    assert rep["touchdown_speed_mps"] <= 1.0, story(rep)
    off = rep["motors_off_after_touchdown_s"]
    assert off is not None and off <= 1.5, f"motors off {off} s after touchdown; {story(rep)}"


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("scenario", RX_LOSS)
def test_receiver_loss_detected_within_250_ms(scenario: str, preset: str) -> None:
    rep = flight(scenario, preset)
    rec = fault(rep, "rx-loss")
    assert rec["detected_ms"] is not None and rec["detected_ms"] <= 250, story(rep)


@pytest.mark.parametrize("preset", PRESETS)
def test_low_battery_acted_on_within_2_s_of_crossing(preset: str) -> None:
    rep = flight("low-battery", preset)
    rec = fault(rep)
    assert rec["bat_crit_v"] is not None, "the firmware has no BAT_CRIT parameter"
    assert rec["crossed_s"] is not None, \
        f"the filtered voltage never crossed BAT_CRIT {rec['bat_crit_v']} V; {story(rep)}"
    acted = rec["acted_after_crossing_ms"]
    assert acted is not None and acted <= 2000, story(rep)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("scenario", ("stick-glitch", "gcs-disarm", "sense-lead",
                                      "peer-takeover"))
def test_no_disarm_in_flight(scenario: str, preset: str) -> None:
    """The glitch, the unforced DISARM, the lost sense lead and the peer leave the vehicle
    armed until the pilot lands and disarms it."""
    rep = flight(scenario, preset)
    fault(rep)
    assert rep["interventions"]["disarms_by_firmware"] == 0, story(rep)


@pytest.mark.parametrize("preset", PRESETS)
def test_gcs_disarm_without_force_code_is_refused(preset: str) -> None:
    rep = flight("gcs-disarm", preset)
    rec = fault(rep)
    acks = [e["what"] for e in rec["events"] if e["what"].startswith("COMMAND_ACK")]
    assert acks, f"no COMMAND_ACK; {story(rep)}"
    assert "ACCEPTED" not in acks[0], story(rep)


@pytest.mark.parametrize("preset", PRESETS)
def test_peer_takes_nothing_over(preset: str) -> None:
    rep = flight("peer-takeover", preset)
    rec = fault(rep)
    whats = [e["what"] for e in rec["events"]]
    assert "mode offboard" not in whats, story(rep)
    assert "no parameter changed" in rec["outcome"], rec["outcome"]
    assert rep["max_alt_above_injection_m"] <= 0.5, story(rep)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("scenario", ("imu-intermittent", "imu-frozen", "sense-lead"))
def test_sensor_fault_is_reported(scenario: str, preset: str) -> None:
    """A degraded or implausible sensor is said (health bit or a warning STATUSTEXT)."""
    rep = flight(scenario, preset)
    rec = fault(rep)
    assert rec["detected_ms"] is not None, story(rep)


@pytest.mark.parametrize("preset", PRESETS)
def test_offboard_client_had_the_controls_when_the_receiver_died(preset: str) -> None:
    """The scenario really is an offboard flight: the firmware was in offboard mode, flown by
    the client, when the receiver went (checks the scenario, not the firmware's reaction)."""
    rep = flight("rx-loss-offboard", preset)
    rec = fault(rep, "rx-loss")
    assert rep["injection_alt_m"] == pytest.approx(1.5, abs=0.2)
    assert rec["injected_s"] > 12.0
    # the mode the firmware reported in the tick of the loss
    assert rep["mode_at_injection"] == 1, story(rep)
