"""The fault-injection framework itself: each fault reaches the firmware the way it should,
triggers fire when they should, the telemetry reader finds the frames, the report has its
fields. (Whether the firmware copes is tests/test_fault_scenarios.py.)"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest

from megafc.plant.battery import Battery
from megafc.scenario.faults import MotorFail, Trigger
from megafc.scenario.gcs import MSG_COMMAND_ACK, MSG_STATUSTEXT, Peer, TelemetryReader, mav
from megafc.scenario.runner import RunConfig, RunResult, run
from megafc.sil.backend import SilBackend
from megafc.sil.chips import MPU_ADDR, REG_ACCEL_XOUT_H

Probe = Callable[[SilBackend], Any]


class Probed(SilBackend):
    """The SIL backend, recording something of the firmware after every tick."""

    def __init__(self, probe: Probe) -> None:
        super().__init__()
        self.probe = probe
        self.trace: list[tuple[float, Any]] = []

    def tick(self, now_us, mpu, mag, adc, sticks):  # type: ignore[no-untyped-def]
        esc = super().tick(now_us, mpu, mag, adc, sticks)
        self.trace.append((now_us * 1e-6, self.probe(self)))
        return esc


def fly(scenario: str, probe: Probe | None = None, **kw: Any) -> tuple[RunResult, Probed]:
    backend = Probed(probe or (lambda b: None))
    return run(RunConfig(scenario=scenario, seed=3, **kw), backend), backend


def injected(res: RunResult) -> float:
    t = res.report["faults"][0]["injected_s"]
    assert t is not None
    return t


def split(trace: list[tuple[float, Any]], t0: float) -> tuple[list[Any], list[Any]]:
    return [v for t, v in trace if t < t0], [v for t, v in trace if t >= t0]


def test_trigger_waits_for_phase_time_and_altitude() -> None:
    trig = Trigger(phase="hover", after_s=1.0, alt_m=1.5, alt_tol_m=0.15)
    assert not trig.due(20.0, "settle", 5.0, 1.5)
    assert not trig.due(20.0, "hover", 0.9, 1.5)
    assert not trig.due(20.0, "hover", 1.2, 1.7)
    assert trig.due(20.0, "hover", 1.2, 1.4)
    assert not Trigger(at_s=5.0).due(4.9, "x", 0.0, 0.0)
    assert Trigger(at_s=5.0).due(5.0, "x", 0.0, 0.0)


def test_reader_finds_frames_split_anywhere_and_skips_the_rest() -> None:
    veh = Peer(sysid=1, compid=1)
    text = veh.pack(veh.mav.statustext_encode(mav.MAV_SEVERITY_WARNING, b"Battery low"))
    ack = veh.pack(veh.mav.command_ack_encode(400, mav.MAV_RESULT_DENIED))
    att = veh.pack(veh.mav.attitude_encode(0, 0.1, 0.2, 0.3, 0, 0, 0))
    stream = att + b"\xfd\x01garbage" + text + att + ack
    r = TelemetryReader()
    out = []
    for i in range(0, len(stream), 7):  # arbitrary chunks, frames cut in the middle
        out += r.feed(stream[i:i + 7], float(i))
    assert [m.msgid for m in out] == [MSG_STATUSTEXT, MSG_COMMAND_ACK]
    assert out[0].fields["text"] == "Battery low" and out[0].fields["severity"] == 4
    assert out[1].describe() == "COMMAND_ACK COMPONENT_ARM_DISARM DENIED"


def test_rx_loss_stops_every_pulse() -> None:
    res, b = fly("rx-loss", lambda b: int(b.fw.state.rc.pulses))
    before, after = split(b.trace, injected(res) + 0.03)  # the frame in flight completes
    assert before[-1] > before[0] + 1000
    assert after[0] == after[-1]


def test_imu_fail_takes_the_mpu_off_the_bus() -> None:
    res, b = fly("imu-fail", lambda b: bool(b.fw.mpu.present))
    before, after = split(b.trace, injected(res) + 0.004)  # injected after that tick ran
    assert all(before) and not any(after)


def test_imu_intermittent_lets_one_read_in_16_through() -> None:
    res, b = fly("imu-intermittent", lambda b: (int(b.fw.state.mpu.reads),
                                                int(b.fw.state.mpu.errors)))
    _, after = split(b.trace, injected(res))
    window = after[:16 * 40]
    good = window[-1][0] - window[0][0]
    errors = window[-1][1] - window[0][1]
    # one transfer per tick: one in 16 good, the rest failed
    assert good == pytest.approx(len(window) / 16, abs=2)
    assert errors == pytest.approx(len(window) * 15 / 16, abs=2)


def test_imu_frozen_serves_the_same_14_bytes() -> None:
    def regs(b: SilBackend) -> bytes:
        return bytes(b.fw.mpu.regs[REG_ACCEL_XOUT_H:REG_ACCEL_XOUT_H + 14])

    res, b = fly("imu-frozen", regs)
    before, after = split(b.trace, injected(res) + 0.004)
    assert len(set(before[-50:])) > 40  # a live sensor's noise never repeats
    assert len(set(after)) == 1
    assert b.fw.mpu.addr == MPU_ADDR


def test_stick_glitch_is_one_receiver_frame() -> None:
    res, b = fly("stick-glitch", lambda b: (int(b.fw.state.rc.width_us[2]),
                                            int(b.fw.state.rc.width_us[3])))
    t0 = injected(res)
    glitch = [t for t, (thr, yaw) in b.trace if t0 - 0.1 < t < t0 + 1.0 and thr <= 1000
              and yaw >= 2000]
    # one 20 ms frame: the decoder holds those widths until the next frame, 5 ticks
    assert 4 <= len(glitch) <= 6
    assert max(glitch) - min(glitch) < 0.025


def test_sense_lead_reads_zero_volts() -> None:
    res, b = fly("sense-lead", lambda b: float(b.fw.state.bat.volts))
    before, after = split(b.trace, injected(res))
    assert before[-1] > 11.0 and after[-1] < 0.5


def test_motor_fail_cuts_one_pulse_between_firmware_and_plant() -> None:
    assert MotorFail(Trigger(), 0).esc((1500, 1510, 1520, 1530)) == (1000, 1510, 1520, 1530)
    res, _ = fly("motor-fail")
    log = res.log
    after = log["t"] >= injected(res)
    # a quad without M1 cannot stay level, whatever the firmware commands
    assert res.report["max_tilt_deg"] > 45.0
    assert log["esc1"][after][:10].max() > 1100  # the firmware still drives M1


def test_battery_drain_faster_keeps_the_charge_and_shortens_it() -> None:
    bat = Battery(3, 2200.0, 0.02, 0.35, charge_used_mah=1100.0)
    bat.drain_faster(10.0)
    assert bat.soc == pytest.approx(0.5) and bat.capacity_mah == pytest.approx(220.0)
    res, _ = fly("low-battery")
    assert res.report["battery"]["min_v"] < 9.6  # the pack went all the way down in flight


def test_mavlink_faults_reach_the_firmware() -> None:
    """gcs-disarm and peer-takeover frames are real MAVLink the firmware answers."""
    for scenario, expect in (("gcs-disarm", "COMMAND_ACK COMPONENT_ARM_DISARM"),
                             ("peer-takeover", "COMMAND_ACK DO_SET_MODE")):
        res, _ = fly(scenario)
        whats = [e["what"] for e in res.report["faults"][0]["events"]]
        assert any(w.startswith(expect) for w in whats), whats


def test_offboard_client_flies_the_vehicle() -> None:
    res, _ = fly("rx-loss-offboard", duration=8.0)
    log = res.log
    offb = log["mode"] == 1
    assert offb.any()
    alt = log["alt"][offb]
    assert abs(float(alt.mean()) - 1.5) < 0.3  # the client holds its altitude


def test_report_fields_and_determinism() -> None:
    a = fly("rx-loss")[0].report
    b = fly("rx-loss")[0].report
    for key in ("faults", "touchdown_speed_mps", "touchdown_s", "motors_off_after_touchdown_s",
                "injection_alt_m", "max_alt_above_injection_m", "crashed", "final_state",
                "interventions", "armed_at_end", "mode_at_injection"):
        assert key in a
    f = a["faults"][0]
    assert set(f) >= {"fault", "injected_s", "detected_ms", "action", "outcome"}
    for rep in (a, b):
        rep.pop("wall_seconds"), rep.pop("realtime_factor")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    nominal = run(RunConfig(scenario="hover", duration=2.0), SilBackend()).report
    assert "faults" not in nominal and nominal["interventions"]["failsafes"] == 0


def test_reader_agrees_with_pymavlink_on_the_firmware_stream() -> None:
    class Tap(SilBackend):
        def __init__(self) -> None:
            super().__init__()
            self.raw = bytearray()

        def uart_tx(self, max_bytes: int) -> bytes:
            out = super().uart_tx(max_bytes)
            self.raw += out
            return out

    b = Tap()
    res = run(RunConfig(scenario="gcs-disarm", seed=3), b)
    ref = mav.MAVLink(None)
    ref.robust_parsing = True
    want = [m for m in ref.parse_buffer(bytes(b.raw)) or []
            if m.get_msgId() in (MSG_STATUSTEXT, MSG_COMMAND_ACK)]
    got = [m for m in TelemetryReader().feed(bytes(b.raw), 0.0)
           if m.msgid in (MSG_STATUSTEXT, MSG_COMMAND_ACK)]
    assert len(b.raw) > 20_000 and len(want) >= 5
    assert [m.get_msgId() for m in want] == [m.msgid for m in got]
    assert res.report["faults"][0]["detected_ms"] is not None


def test_faults_command_prints_a_row_per_flight(capsys: pytest.CaptureFixture[str]) -> None:
    from megafc.cli import main

    assert main(["faults", "--scenario", "sense-lead", "--preset", "q450", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["scenario"], r["preset"]) for r in rows] == [("sense-lead", "q450")]
    assert set(rows[0]) >= {"crashed", "touchdown_speed_mps", "final_state", "detected_ms"}


def test_a_fault_the_backend_cannot_inject_stops_before_the_flight() -> None:
    from megafc.scenario.backend import FaultUnsupported

    class NoBusErrors(SilBackend):
        imu_faults = frozenset({"absent", "present"})

    with pytest.raises(FaultUnsupported, match="nack_once"):
        run(RunConfig(scenario="imu-intermittent"), NoBusErrors())
