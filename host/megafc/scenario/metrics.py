"""Scores of a flight, computed from its log: the report's numbers."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from megafc.scenario.lockstep import TICK_US
from megafc.scenario.log import FlightLog

if TYPE_CHECKING:
    from megafc.plant import Quadrotor
    from megafc.scenario.backend import FirmwareBackend
    from megafc.scenario.runner import RunConfig

STEP_MIN_RAD = math.radians(5.0)  # a setpoint change this big is a step
SETTLE_BAND = 0.05


def wrap_pi(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def tilt_deg(roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0)))


def rms_deg(err: np.ndarray) -> float:
    return float(np.degrees(np.sqrt(np.mean(err ** 2)))) if err.size else float("nan")


def peak_deg(err: np.ndarray) -> float:
    return float(np.degrees(np.max(np.abs(err)))) if err.size else float("nan")


def step_response(t: np.ndarray, y: np.ndarray, target: float) -> dict[str, float]:
    """Rise (10-90 %), overshoot and 5 % settling of y towards target, from y[0] at t[0]."""
    y0 = y[0]
    amp = target - y0
    r = (y - y0) / amp
    t = t - t[0]
    above10 = np.nonzero(r >= 0.1)[0]
    above90 = np.nonzero(r >= 0.9)[0]
    rise = float(t[above90[0]] - t[above10[0]]) if above10.size and above90.size else math.inf
    overshoot = max(0.0, float(np.max(r) - 1.0) * 100.0)
    outside = np.nonzero(np.abs(r - 1.0) > SETTLE_BAND)[0]
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] + 1 < t.size:
        settle = float(t[outside[-1] + 1])
    else:
        settle = math.inf
    return {"rise_s": rise, "overshoot_pct": overshoot, "settle_s": settle,
            "amplitude_deg": math.degrees(amp)}


def find_steps(log: FlightLog, sp: np.ndarray, y: np.ndarray, prefix: str
               ) -> list[dict[str, float]]:
    """Each setpoint jump inside the scenario's step phases, scored until the next jump."""
    in_phase = log.mask(*log.phase_starting(prefix))
    t = log["t"]
    jumps = np.nonzero((np.abs(np.diff(sp)) >= STEP_MIN_RAD) & in_phase[1:])[0] + 1
    out = []
    for k, start in enumerate(jumps):
        end = jumps[k + 1] if k + 1 < jumps.size else int(np.nonzero(in_phase)[0][-1]) + 1
        if end - start < 10:
            continue
        res = step_response(t[start:end], y[start:end], float(sp[start]))
        res["t_s"] = float(t[start])
        out.append(res)
    return out


def worst(steps: list[dict[str, float]]) -> dict[str, float]:
    if not steps:
        return {}
    return {k: max(s[k] for s in steps) for k in ("rise_s", "overshoot_pct", "settle_s")}


def final_state(plant: Quadrotor, log: FlightLog) -> str:
    if plant.crashed:
        return f"crashed: {plant.crash_reason}"
    armed = bool(log["armed"][-1]) if log["armed"].size else False
    if plant.on_ground and not armed:
        return "disarmed on the ground"
    if plant.on_ground:
        return "armed on the ground"
    return "airborne" + (" (armed)" if armed else " (disarmed!)")


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _clean(obj: Any) -> Any:
    """JSON has no inf/NaN: they become null."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    if isinstance(obj, float):
        return _finite(obj)
    return obj


BOARD_KEYS = ("loop_cycles", "cpu_load_pct", "stack_free_min_bytes", "esc_period_jitter_us",
              "emulated_mhz")


def build_report(cfg: RunConfig, backend: FirmwareBackend, plant: Quadrotor, log: FlightLog,
                 wall_s: float) -> dict[str, Any]:
    t = log["t"]
    sim_s = float(t[-1]) if t.size else 0.0
    armed = log["armed"] > 0.5
    airborne = armed & (log["on_ground"] < 0.5)
    hover = log.mask("hover")

    att_err = {ax: log[f"sp_{ax}"][hover] - log[ax][hover] for ax in ("roll", "pitch")}
    est = {}
    for ax in ("roll", "pitch"):
        est[ax] = rms_deg(wrap_pi(log[f"est_{ax}"][airborne] - log[ax][airborne]))
    # Yaw is gyro-integrated from zero at arming: compare headings relative to that moment.
    if armed.any():
        i0 = int(np.nonzero(armed)[0][0])
        dyaw = wrap_pi((log["est_yaw"] - log["est_yaw"][i0]) - (log["yaw"] - log["yaw"][i0]))
        est["yaw"] = rms_deg(dyaw[airborne])
    else:
        est["yaw"] = float("nan")

    steps: dict[str, Any] = {}
    if log.phase_starting("step_"):
        for ax in ("roll", "pitch"):
            found = find_steps(log, log[f"sp_{ax}"], log[ax], f"step_{ax}")
            steps[ax] = {**worst(found), "each": found}
        found = find_steps(log, log["sp_yaw_rate"], log["r"], "step_yaw")
        steps["yaw_rate"] = {**worst(found), "each": found}

    heading: dict[str, Any] = {}
    turn = log.mask("yaw_turn")
    if turn.any():
        # Absolute: with the magnetometer the firmware's yaw is true heading, not "since arming".
        err = wrap_pi(log["est_yaw"][turn] - log["yaw"][turn])
        heading = {"rms_deg": rms_deg(err), "max_deg": peak_deg(err),
                   "turned_deg": float(np.degrees(np.sum(np.abs(np.diff(np.unwrap(
                       log["yaw"][turn]))))))}

    alt_err = log["alt"][hover] - log["alt_target"][hover]
    report: dict[str, Any] = {
        "scenario": cfg.scenario,
        "backend": backend.name,
        "preset": cfg.preset,
        "seed": cfg.seed,
        "imu": cfg.imu,
        "params": dict(cfg.params),
        "sim_seconds": round(sim_s, 3),
        "wall_seconds": round(wall_s, 3),
        "realtime_factor": round(sim_s / wall_s, 1) if wall_s > 0 else None,
        "armed": bool(armed.any()),
        "crashed": bool(plant.crashed),
        "crash_reason": plant.crash_reason or None,
        "attitude_rms_deg": {ax: rms_deg(e) for ax, e in att_err.items()},
        "attitude_peak_deg": {ax: peak_deg(e) for ax, e in att_err.items()},
        "estimate_error_rms_deg": est,
        "steps": steps,
        "heading_error": heading,
        "altitude_rms_m": float(np.sqrt(np.mean(alt_err ** 2))) if alt_err.size else None,
        "loop_overruns": backend.loop_overruns(),
        "max_tilt_deg": float(np.max(tilt_deg(log["roll"], log["pitch"]))) if t.size else 0.0,
        "battery": {
            "start_v": float(log["vbat"][0]) if t.size else None,
            "end_v": float(log["vbat"][-1]) if t.size else None,
            "min_v": float(np.min(log["vbat"])) if t.size else None,
            "charge_used_mah": round(plant.charge_used_mah, 1),
        },
        "flight_seconds": round(float(np.sum(airborne)) * TICK_US * 1e-6, 2),
        "final_state": final_state(plant, log),
    }
    # The board's own figures, measured by the HIL harness; None where there is no board (SIL).
    board = getattr(backend, "board_figures", None)
    figures = board() if board is not None else {}
    for key in BOARD_KEYS:
        report[key] = figures.get(key)
    return _clean(report)
