"""The report as people read it: a short summary table; and as files: JSON."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

# Goals of the SIL issue; floors, shown next to the measured value.
GOALS = {
    "attitude_rms": 0.5,
    "attitude_peak": 1.15,
    "estimate_rms": 0.25,
    "rise_s": 0.12,
    "overshoot_pct": 8.0,
    "settle_s": 0.4,
}


def _f(x: Any, fmt: str = "{:.3f}") -> str:
    return "-" if x is None else fmt.format(x)


def speed_text(factor: float | None) -> str:
    """Real-time factor as read: one decimal below 10x (0.6x, not "1x"), whole numbers above."""
    if factor is None:
        return "-"
    return f"{factor:.1f}x" if factor < 10.0 else f"{factor:.0f}x"


def summary_table(rep: dict[str, Any]) -> str:
    rows: list[tuple[str, str, str]] = []
    att, peak = rep["attitude_rms_deg"], rep["attitude_peak_deg"]
    est = rep["estimate_error_rms_deg"]
    rows.append(("scenario / preset / seed", f"{rep['scenario']} / {rep['preset']} / {rep['seed']}",
                 rep["backend"]))
    rows.append(("sim time / wall time",
                 f"{rep['sim_seconds']:.1f} s / {rep['wall_seconds']:.2f} s",
                 f"{speed_text(rep['realtime_factor'])} real time"))
    rows.append(("armed / crashed", f"{rep['armed']} / {rep['crashed']}", rep["final_state"]))
    rows.append(("attitude RMS roll, pitch [deg]", f"{_f(att['roll'])}, {_f(att['pitch'])}",
                 f"goal <= {GOALS['attitude_rms']}"))
    rows.append(("attitude peak roll, pitch [deg]", f"{_f(peak['roll'])}, {_f(peak['pitch'])}",
                 f"goal <= {GOALS['attitude_peak']}"))
    rows.append(("estimate RMS roll, pitch, yaw [deg]",
                 f"{_f(est['roll'])}, {_f(est['pitch'])}, {_f(est['yaw'])}",
                 f"goal <= {GOALS['estimate_rms']} (roll, pitch)"))
    for ax, st in rep.get("steps", {}).items():
        if st.get("rise_s") is None and "each" not in st:
            continue
        rows.append((f"{ax} step rise / overshoot / settle",
                     f"{_f(st.get('rise_s'))} s / {_f(st.get('overshoot_pct'), '{:.1f}')} % / "
                     f"{_f(st.get('settle_s'))} s",
                     f"goal <= {GOALS['rise_s']} s / {GOALS['overshoot_pct']} % / "
                     f"{GOALS['settle_s']} s" if ax != "yaw_rate" else "worst of "
                     f"{len(st.get('each', []))}"))
    hd = rep.get("heading_error") or {}
    if hd:
        rows.append(("heading error RMS / max [deg]", f"{_f(hd.get('rms_deg'))} / "
                     f"{_f(hd.get('max_deg'))}", f"over a {_f(hd.get('turned_deg'), '{:.0f}')} "
                     "deg yaw turn, goal <= 1 RMS"))
    rows.append(("altitude RMS in hover [m]", _f(rep.get("altitude_rms_m")), "pilot by eye"))
    bat = rep["battery"]
    rows.append(("battery start / end / min [V]",
                 f"{_f(bat['start_v'], '{:.2f}')} / {_f(bat['end_v'], '{:.2f}')} / "
                 f"{_f(bat['min_v'], '{:.2f}')}", f"{bat['charge_used_mah']} mAh used"))
    rows.append(("max tilt [deg] / loop overruns", f"{rep['max_tilt_deg']:.2f} / "
                 f"{rep['loop_overruns']}", ""))
    rows.extend(_board_rows(rep))
    rows.extend(_fault_rows(rep))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b:<{w1}}  {c}".rstrip() for a, b, c in rows)


def _board_rows(rep: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The board's own figures (HIL: measured in simavr); none in SIL."""
    loop = rep.get("loop_cycles")
    if not loop:
        return []
    load = rep["cpu_load_pct"]
    return [
        ("loop cycles max / mean", f"{loop['max']} / {loop['mean']:.0f}",
         f"of {loop['budget']} per 4 ms tick"),
        ("CPU load max / mean [%]", f"{load['max']:.1f} / {load['mean']:.1f}", ""),
        ("free stack [B] / ESC jitter [us]",
         f"{rep['stack_free_min_bytes']} / {rep['esc_period_jitter_us']:.4f}",
         f"emulated at {_f(rep['emulated_mhz'], '{:.1f}')} MHz (board 16)"),
    ]


def _fault_rows(rep: dict[str, Any]) -> list[tuple[str, str, str]]:
    if "faults" not in rep:
        return []
    rows = []
    for f in rep["faults"]:
        det = "-" if f["detected_ms"] is None else f"{f['detected_ms']} ms ({f['detected_by']})"
        rows.append((f"fault {f['fault']}", f"at {_f(f['injected_s'], '{:.2f}')} s, "
                     f"{_f(f['inject_alt_m'], '{:.2f}')} m", f"detected {det}"))
        rows.append(("  firmware did", "", f["action"] or "-"))
    rows.append(("touchdown speed [m/s] / motors off [s]",
                 f"{_f(rep['touchdown_speed_mps'])} / {_f(rep['motors_off_after_touchdown_s'])}",
                 f"climb above injection {_f(rep['max_alt_above_injection_m'])} m"))
    return rows


def write_json(rep: dict[str, Any], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rep, indent=2) + "\n")
