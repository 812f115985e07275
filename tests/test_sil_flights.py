"""Whole flights of the native firmware against the plant, with the issue's goals asserted."""

from __future__ import annotations

import json

import pytest

from megafc.scenario.runner import RunConfig, RunResult, run
from megafc.sil.backend import SilBackend


def fly(scenario: str, **kw) -> RunResult:
    return run(RunConfig(scenario=scenario, **kw), SilBackend())


@pytest.fixture(scope="module")
def hover() -> RunResult:
    return fly("hover")


@pytest.fixture(scope="module")
def steps() -> RunResult:
    return fly("steps")


def test_hover_arms_holds_lands_disarms(hover):
    r = hover.report
    assert r["armed"] and not r["crashed"]
    assert r["final_state"] == "disarmed on the ground"
    assert r["flight_seconds"] > 20.0
    assert r["loop_overruns"] == 0
    # Held the altitude the pilot asked for while hovering.
    assert r["altitude_rms_m"] < 0.3


def test_hover_attitude_goals(hover):
    r = hover.report
    for ax in ("roll", "pitch"):
        assert r["attitude_rms_deg"][ax] <= 0.5
        assert r["attitude_peak_deg"][ax] <= 1.15
        assert r["estimate_error_rms_deg"][ax] <= 0.25


def test_motors_idle_before_arming_and_after_disarm(hover):
    log = hover.log
    disarmed = log["armed"] < 0.5
    for i in range(1, 5):
        assert (log[f"esc{i}"][disarmed] == 1000).all()


def test_steps_meet_goals(steps):
    r = steps.report
    assert not r["crashed"] and r["final_state"] == "disarmed on the ground"
    for ax in ("roll", "pitch"):
        each = r["steps"][ax]["each"]
        assert len(each) == 4  # +10, back, -10, back
        assert all(abs(abs(s["amplitude_deg"]) - 10.0) < 1.5 for s in each)
        assert r["steps"][ax]["rise_s"] <= 0.12
        assert r["steps"][ax]["overshoot_pct"] <= 8.0
        assert r["steps"][ax]["settle_s"] <= 0.4
    yaw = r["steps"]["yaw_rate"]
    assert len(yaw["each"]) == 4 and yaw["settle_s"] is not None


def test_same_seed_same_report_other_seed_differs():
    a = fly("hover", seed=7, duration=4.0).report
    b = fly("hover", seed=7, duration=4.0).report
    c = fly("hover", seed=8, duration=4.0).report
    for rep in (a, b, c):
        for key in ("wall_seconds", "realtime_factor"):
            rep.pop(key)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert a["attitude_rms_deg"] != c["attitude_rms_deg"]


def test_battery_compensation_holds_altitude_better():
    on = fly("battery", duration=150.0).report
    off = fly("battery", duration=150.0, params={"BAT_COMP": 0.0}).report
    assert on["battery"]["min_v"] < on["battery"]["start_v"] - 0.5  # the pack really sagged
    assert not on["crashed"] and not off["crashed"]
    assert off["altitude_rms_m"] > 2.0 * on["altitude_rms_m"]


@pytest.mark.parametrize(("preset", "frame"), [("thesis", "plus"), ("q450", "x")])
def test_other_frame_and_preset_fly(preset, frame):
    """The thesis model is a '+' frame: mixer and plant agree on it; q450 flies too."""
    r = fly("hover", duration=5.0, preset=preset, frame=frame).report
    assert r["final_state"] == "disarmed on the ground"
    assert r["attitude_rms_deg"]["roll"] < 0.5 and r["attitude_rms_deg"]["pitch"] < 0.5


def test_wrong_frame_parameter_crashes():
    """The mixer's frame matters: an X mixer on a '+' airframe cannot hold attitude."""
    from megafc.plant import get_preset
    from megafc.scenario import runner

    class WrongFrame(SilBackend):
        def set_param(self, name, value):
            super().set_param(name, 1.0 - value if name == "FRAME" else value)

    r = runner.run(RunConfig(scenario="hover", duration=5.0, frame="plus"), WrongFrame()).report
    assert get_preset("thesis", "plus").frame == "plus"
    # It crashes, or at best wobbles many times worse than the right mixer flies (SIL seeds
    # 1-6: crashes in three, 0.4-1.1 deg RMS in the others against 0.05-0.08 deg).
    assert r["crashed"] or r["max_tilt_deg"] > 20.0 or \
        max(r["attitude_rms_deg"]["roll"], r["attitude_rms_deg"]["pitch"]) > 0.3
