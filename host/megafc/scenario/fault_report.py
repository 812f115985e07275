"""The report fields of a fault scenario, and the firmware's interventions in any flight."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from megafc.scenario.fault_events import (
    EventColumns,
    FwEvent,
    counts_as_detection,
    firmware_events,
)
from megafc.scenario.fault_run import FaultRun
from megafc.scenario.faults import BatteryDrain
from megafc.scenario.lockstep import TICK_US
from megafc.scenario.log import FlightLog

if TYPE_CHECKING:
    from megafc.scenario.backend import FirmwareBackend

EVENTS_KEPT = 12  # per fault, in the report
PILOT_DISARM_PHASE = "disarm"
PILOT_LAND_PHASE = "land"


def _pilot_disarm(log: FlightLog) -> np.ndarray:
    """Ticks where a disarm is the pilot's: the disarm gesture, or on the ground after the
    pilot landed (a firmware that disarms itself once landed is not intervening)."""
    gesture = log.mask(PILOT_DISARM_PHASE)
    landed = log.mask(PILOT_LAND_PHASE) & (log["on_ground"] > 0.5)
    return gesture | landed


def _cols(log: FlightLog) -> EventColumns:
    return EventColumns(log["t"], log["fs_phase"], log["armed"], log["mode"], log["health"],
                        _pilot_disarm(log))


def interventions(log: FlightLog) -> dict[str, Any]:
    """Failsafes and disarms the firmware made on its own (not the pilot's disarm gesture, not
    on the ground after the pilot's landing), IMU health drops: the no-false-positive figures
    of a nominal flight."""
    if not log["t"].size:
        return {"failsafes": 0, "failsafe_s": 0.0, "disarms_by_firmware": 0, "health_lost": 0}
    fs = log["fs_phase"]
    engaged = int(np.sum((fs[1:] != 0) & (fs[:-1] == 0)) + (fs[0] != 0))
    armed = log["armed"] > 0.5
    drops = np.nonzero(armed[:-1] & ~armed[1:])[0] + 1
    by_fw = int(np.sum(~_pilot_disarm(log)[drops]))
    health = log["health"].astype(np.int64)
    imu_lost = ((health[:-1] & 0x03) == 0x03) & ((health[1:] & 0x03) != 0x03)
    return {"failsafes": engaged, "failsafe_s": round(float(np.sum(fs != 0)) * TICK_US * 1e-6, 3),
            "disarms_by_firmware": by_fw, "health_lost": int(np.sum(imu_lost))}


def _param(backend: FirmwareBackend, name: str) -> float | None:
    try:
        return float(backend.param(name))
    except (KeyError, ValueError):
        return None


def _ms(dt_s: float) -> int:
    return round(dt_s * 1000.0)


def _fault_record(f: Any, events: list[FwEvent], log: FlightLog, fr: FaultRun,
                  final_state: str) -> dict[str, Any]:
    rec: dict[str, Any] = {"fault": f.name, "trigger": f.trigger.describe(),
                           "injected_s": None, "inject_alt_m": None, "detected_ms": None,
                           "detected_by": None, "action": "not injected", "outcome": final_state}
    if f.injected_s is None:
        return rec
    t0 = f.injected_s
    after = [e for e in events if e.t >= t0 - 1e-9]
    rec["injected_s"] = round(t0, 3)
    rec["inject_alt_m"] = round(float(f.inject_alt), 3)
    hit = next((e for e in after if counts_as_detection(f, e)), None)
    if hit is not None:
        rec["detected_ms"] = _ms(hit.t - t0)
        rec["detected_by"] = hit.what
    # Each kind of reaction once, at its first time (a flapping health bit would fill it).
    seen: dict[str, FwEvent] = {}
    for e in after:
        seen.setdefault(e.what, e)
    firsts = sorted(seen.values(), key=lambda e: e.t)
    shown = [f"+{_ms(e.t - t0)} ms {e.what}" for e in firsts if e.kind != "param"]
    rec["action"] = "; ".join(shown[:6]) if shown else "none"
    rec["events"] = [{"ms": _ms(e.t - t0), "what": e.what} for e in firsts[:EVENTS_KEPT]]
    if f.notes:
        rec["notes"] = list(f.notes)
    extra = f.outcome(fr.ctx)
    rec["outcome"] = final_state + (f"; {extra}" if extra else "")
    if isinstance(f, BatteryDrain):
        rec.update(_battery_crossing(f, events, log, fr))
    return rec


def _battery_crossing(f: BatteryDrain, events: list[FwEvent], log: FlightLog,
                      fr: FaultRun) -> dict[str, Any]:
    """When the firmware's own filtered voltage crossed its BAT_CRIT, and how long it took to
    act (failsafe or disarm) from then."""
    crit = _param(fr.ctx.backend, "BAT_CRIT")
    out: dict[str, Any] = {"bat_crit_v": crit, "crossed_s": None, "acted_after_crossing_ms": None}
    if crit is None:
        out["note"] = "the firmware has no BAT_CRIT parameter"
        return out
    t, v = log["t"], log["fc_vbat"]
    below = np.nonzero((t >= (f.injected_s or 0.0)) & (v < crit) & (v > 1.0))[0]
    if not below.size:
        return out
    tc = float(t[below[0]])
    out["crossed_s"] = round(tc, 3)
    act = next((e for e in events if e.t >= tc - 1.0 and e.kind in f.detects), None)
    if act is not None:
        out["acted_after_crossing_ms"] = _ms(act.t - tc)
        out["acted_by"] = act.what
    return out


def fault_fields(fr: FaultRun, log: FlightLog, final_state: str) -> dict[str, Any]:
    """`faults`, touchdown, motors-off time and the climb above the injection altitude."""
    events = firmware_events(_cols(log), fr.messages)
    faults = fr.faults
    out: dict[str, Any] = {
        "faults": [_fault_record(f, events, log, fr, final_state) for f in faults],
        "touchdown_speed_mps": None, "touchdown_s": None, "motors_off_after_touchdown_s": None,
        "injection_alt_m": None, "max_alt_above_injection_m": None,
        "mode_at_injection": None,
        "armed_at_end": bool(log["armed"][-1] > 0.5) if log["t"].size else False,
    }
    t0 = fr.first_inject_s
    if t0 is None:
        return out
    t = log["t"]
    first = next(f for f in faults if f.injected_s == t0)
    after = t >= t0
    inject_alt = first.inject_alt
    assert inject_alt is not None  # set together with injected_s
    out["injection_alt_m"] = round(float(inject_alt), 3)
    out["mode_at_injection"] = int(log["mode"][after][0])
    out["max_alt_above_injection_m"] = round(float(np.max(log["alt"][after]) - inject_alt), 3)
    if fr.touchdown is not None:
        td_t, td_v = fr.touchdown
        out["touchdown_s"] = round(td_t, 3)
        out["touchdown_speed_mps"] = round(td_v, 3)
        out["motors_off_after_touchdown_s"] = _motors_off_after(log, td_t)
    return out


def _motors_off_after(log: FlightLog, td_t: float) -> float | None:
    """Time from touchdown until all four ESC pulses are 1000 us for the rest of the flight
    (0 if they already were); None if they never stop."""
    esc = np.stack([log[f"esc{i}"] for i in range(1, 5)])
    off = np.all(esc <= 1000.0, axis=0)
    if not off[-1]:
        return None
    running = np.nonzero(~off)[0]
    start = int(running[-1]) + 1 if running.size else 0
    return round(max(0.0, float(log["t"][start]) - td_t), 3)
