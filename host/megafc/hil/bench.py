#!/usr/bin/env python3
"""AVR figures for `make bench`: flash and static SRAM (avr-size), loop busy cycles per 4 ms tick
(worst and mean of 64,000) and the stack high-water mark, measured in simavr by sim_hil.

Phases, with a virtual MPU6050 (MPU9250 + AK8963 in FLIGHT) on TWI (400 kHz bus timing) and
50 Hz receiver pulses:
DISARMED (>= 2 simulated s after boot and calibration, sticks centred, board level and still),
ARMED (after the stick gesture, throttle 1400 us, same still sensor data) and FLIGHT: the `hover`
scenario flown by the HIL backend, so the sensor registers carry the plant's noisy, moving
values (constant, level data lets the float library take its fast paths and under-reports the
worst tick by ~10 %); its armed ticks are scored. Numbers are cycles measured by the harness:
  tick   = from the frame start (Timer3 wrap, seen as the M1 rising edge) until the CPU sleeps
           again in hal_tick_wait: the loop's latency, every ISR that ran meanwhile included;
  awake  = cycles the CPU was not asleep in each 4 ms frame (loop + all ISRs);
  fw     = the firmware's own fc.busy_max / fc.busy_acc / 64 (Timer5, 0.5 us = 8 cycles).
Run by `megafc bench` (or: python -m megafc.hil.bench [--json] [--seconds S] [--no-build]).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from typing import Any

from megafc.hil import harness


def _phase(h: harness.Hil, seconds: float) -> dict[str, float]:
    h.stats_reset()
    o0 = h.fc_uint("overruns")
    h.run_us(int(seconds * 1e6))
    st = h.stats()
    return {
        "ticks": int(st["ticks"]),
        "tick_max": int(st["tick_max"]),
        "tick_mean": float(st["tick_mean"]),
        "awake_max": int(st["awake_max"]),
        "awake_mean": float(st["awake_mean"]),
        "overruns": int(st["overruns"]),
        "fw_overruns": h.fc_uint("overruns") - o0,
        "fw_busy_max": h.fc_uint("busy_max") * 8,
        "fw_busy_mean": round(h.fc_uint("busy_acc") / 64 * 8, 1),
    }


def _flight(hover_s: float | None, profile: bool = False) -> dict[str, Any]:
    """Per-tick harness statistics over the armed part of a HIL hover (and, with `profile`, the
    profiler's tables over the same window), plus the run's speed."""
    from megafc.hil.backend import HilBackend
    from megafc.scenario.runner import RunConfig, run

    acc: dict[str, Any] = {}

    class Scored(HilBackend):
        """Harness statistics from the first armed tick to the first disarmed one after it
        (frame-aligned by the harness itself; resetting them per runner tick would cut ticks)."""

        def tick(self, now_us: int, mpu: bytes, mag: bytes | None, adc: int,
                 sticks: Sequence[float]) -> tuple[int, int, int, int]:
            esc = super().tick(now_us, mpu, mag, adc, sticks)
            armed = self.sample().armed
            h = self._hil()
            if armed and "start" not in acc:
                h.stats_reset()
                if profile:
                    h.profile(True)
                acc["start"] = now_us
            elif not armed and "start" in acc and "stats" not in acc:
                acc["stats"] = h.stats()
                acc["board"] = self.board_figures()
                acc["heading"] = h.fc_uint("compass.hdg.accepted")
                if profile:
                    h.profile(False)
                    acc["funcs"] = h.profile_table("funcs")
                    acc["stages"] = h.profile_table("stages")
            return esc

    backend = Scored()
    # Calibrated compass: the heading fusion runs in the measured ticks as it does on a board.
    from megafc.plant.sensors import MagConfig
    from megafc.scenario.handheld import calibration_params, true_calibration

    params = calibration_params(true_calibration(MagConfig()))
    cpu0 = os.times()
    try:
        rep = run(RunConfig(scenario="hover", duration=hover_s, params=params),
                  backend).report  # MPU9250
    finally:
        backend.close()
    cpu1 = os.times()
    cpu = (cpu1.user - cpu0.user + cpu1.system - cpu0.system + cpu1.children_user
           - cpu0.children_user + cpu1.children_system - cpu0.children_system)
    st: dict[str, str] = acc.get("stats") or {}
    if not st:
        raise RuntimeError(f"HIL hover did not arm and disarm: {rep['final_state']}")
    out: dict[str, Any] = {
        "ticks": int(st["ticks"]), "tick_max": int(st["tick_max"]),
        "tick_mean": float(st["tick_mean"]), "awake_max": int(st["awake_max"]),
        "awake_mean": float(st["awake_mean"]), "overruns": int(st["overruns"]),
        "fw_overruns": int(rep["loop_overruns"]), "final_state": rep["final_state"],
        "board": acc["board"], "sim_seconds": rep["sim_seconds"],
        "wall_seconds": rep["wall_seconds"], "realtime_factor": rep["realtime_factor"],
        "cpu_seconds": round(cpu, 2),
        "realtime_factor_cpu": round(float(rep["sim_seconds"]) / cpu, 2) if cpu > 0 else None,
        "heading_samples": int(acc.get("heading", 0)),
    }
    if profile:
        out["profile"] = _profile_summary(acc["funcs"], acc["stages"])
    return out


def _profile_summary(funcs: tuple[dict[str, int], dict[str, list[int]]],
                     stages: tuple[dict[str, int], dict[str, list[int]]]) -> dict[str, Any]:
    """Both tables with their accounting: attributed / busy cycles of the window (1.0 = every
    busy cycle counted once), and the in-tick part against the ticks' measured latencies."""
    head, fn_rows = funcs
    shead, stg_rows = stages
    fn = {k: v[0] for k, v in fn_rows.items()}
    stg = {k: v[0] for k, v in stg_rows.items()}
    busy = head["busy"] or 1
    return {
        "busy_cycles": head["busy"], "ticks": head["ticks"],
        "worst_tick": shead.get("worst_tick", 0),
        "stage_max": {k: v[1] for k, v in stg_rows.items()},
        "stage_in_worst": {k: v[2] for k, v in stg_rows.items()},
        "functions_sum": sum(fn.values()), "stages_sum": sum(stg.values()),
        "functions_vs_busy": sum(fn.values()) / busy, "stages_vs_busy": sum(stg.values()) / busy,
        "in_tick": head["in_tick"], "tick_sum": head["tick_sum"],
        "in_tick_vs_tick_sum": head["in_tick"] / (head["tick_sum"] or 1),
        "functions": fn, "stages": stg,
    }


def profile_tables(p: dict[str, Any], top: int = 25) -> str:
    """The two profile tables as text: cycles per armed tick, share of the busy cycles."""
    ticks = int(p["ticks"]) or 1
    busy = int(p["busy_cycles"]) or 1
    lines = [f"  profile of {ticks} armed ticks: functions {100 * p['functions_vs_busy']:.2f} %, "
             f"stages {100 * p['stages_vs_busy']:.2f} % of {busy} busy cycles; in-tick "
             f"{100 * p['in_tick_vs_tick_sum']:.2f} % of the ticks' latencies",
             f"    {'stage / interrupt vector':<28} {'cycles/tick':>11} {'share':>7} "
             f"{'max/tick':>9} {'in worst':>9} (worst tick {p['worst_tick']})"]
    stages: dict[str, int] = p["stages"]
    smax: dict[str, int] = p["stage_max"]
    sworst: dict[str, int] = p["stage_in_worst"]
    for name, c in sorted(stages.items(), key=lambda kv: -kv[1]):
        label = name.split(":", 1)[1].replace("_", " ") if ":" in name else name
        kind = "ISR " if name.startswith("isr:") else ""
        lines.append(f"    {kind + label:<28} {c / ticks:>11.0f} {100 * c / busy:>6.1f}% "
                     f"{smax[name]:>9} {sworst[name]:>9}")
    lines.append(f"    {'function (top ' + str(top) + ')':<28} {'cycles/tick':>11} {'share':>7}")
    funcs: dict[str, int] = p["functions"]
    rest = 0
    for i, (name, c) in enumerate(sorted(funcs.items(), key=lambda kv: -kv[1])):
        if i < top:
            lines.append(f"    {name:<28} {c / ticks:>11.0f} {100 * c / busy:>6.1f}%")
        else:
            rest += c
    if rest:
        lines.append(f"    {'(' + str(len(funcs) - top) + ' more)':<28} {rest / ticks:>11.0f} "
                     f"{100 * rest / busy:>6.1f}%")
    return "\n".join(lines)


def measure(seconds: float = 2.0, build: bool = True, hover_s: float | None = None,
            profile: bool = False) -> dict[str, Any]:
    if build:
        harness.build()
    size = harness.avr_size()
    out: dict[str, Any] = {"flash": size["flash"], "flash_budget": 64 * 1024,
                              "sram_static": size["sram"], "sram_budget": 3072,
                              "data": size["data"], "bss": size["bss"],
                              "tick_budget": harness.FRAME_CYCLES}
    with harness.Hil() as h:
        h.still_mpu6050()
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(6_000_000)  # boot + gyro calibration
        out["disarmed"] = _phase(h, seconds)
        h.rc(1500, 1500, 1000, 1000)
        h.run_us(1_300_000)  # the gesture held past ARM_HOLD
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(1_000_000)
        armed = h.fc_uint("arm.state") == h.enums["ARM_ARMED"]
        h.rc(1500, 1500, 1400, 1500)
        h.run_us(200_000)
        out["armed"] = _phase(h, seconds) if armed else None
        st = h.stats()
        out["stack_sp"] = int(st["stack_sp"])
        out["stack_paint"] = int(st["stack_paint"])
        out["sram_free_min"] = 8192 - size["sram"] - int(st["stack_sp"])
        out["resets"] = int(st["resets"])
    out["bare"] = harness.bare_speed()
    out["flight"] = _flight(hover_s, profile)
    return out


def table(r: dict[str, Any]) -> str:
    lines = [
        "AVR (ATmega2560, simavr 1.6)",
        f"  flash          {r['flash']:>7} B of {r['flash_budget']} "
        f"({100 * r['flash'] / r['flash_budget']:.0f}%)",
        f"  static SRAM    {r['sram_static']:>7} B of {r['sram_budget']} "
        f"(.data {r['data']} + .bss {r['bss']})",
        f"  stack peak     {r['stack_sp']:>7} B (lowest SP; paint says {r['stack_paint']} B)",
        f"  SRAM never used{r['sram_free_min']:>7} B of 8192",
        "  cycles per 4 ms tick (budget 64000):   tick max / mean    awake max / mean   overruns",
    ]
    for name in ("disarmed", "armed", "flight"):
        p = r[name]
        if not p:
            lines.append(f"    {name:<9} (did not arm)")
            continue
        tail = (f"fw busy max {p['fw_busy_max']} mean {p['fw_busy_mean']:.0f}"
                if "fw_busy_max" in p else f"{p['ticks']} armed ticks of a HIL hover")
        lines.append(
            f"    {name:<9} {p['tick_max']:>8} / {p['tick_mean']:>8.0f}  {p['awake_max']:>8} / "
            f"{p['awake_mean']:>8.0f}   {p['overruns']} (fw {p['fw_overruns']}; {tail})")
    f = r["flight"]
    b = f["board"]
    bare = r["bare"]
    lines.append(f"  HIL hover {f['sim_seconds']:.1f} s sim: {f['realtime_factor']}x real time "
                 f"(wall), {f['realtime_factor_cpu']}x per CPU second; bare simavr busy loop "
                 f"{bare['bare']:.2f}x, harness loop on it {bare['harness']:.2f}x "
                 f"({100 * bare['harness'] / bare['bare']:.0f} %), with profiler "
                 f"{bare['harness_profile']:.2f}x")
    lines.append("  goals:")
    prof = f.get("profile")
    checks = [
        ("worst tick <= 32000 cycles", f["tick_max"] <= 32000, f"{f['tick_max']}"),
        ("mean tick <= 22400 cycles", f["tick_mean"] <= 22400, f"{f['tick_mean']:.0f}"),
        ("0 overruns", f["overruns"] == 0 and f["fw_overruns"] == 0,
         f"{f['overruns']} (fw {f['fw_overruns']})"),
        ("free stack >= 1024 B", b["stack_free_min_bytes"] >= 1024,
         f"{b['stack_free_min_bytes']} B"),
        ("ESC period jitter <= 1 us", b["esc_period_jitter_us"] <= 1.0,
         f"{b['esc_period_jitter_us']:.4f} us"),
        ("HIL >= 3x real time (hover, one core)", (f["realtime_factor"] or 0) >= 3.0,
         f"{f['realtime_factor']}x wall, {f['realtime_factor_cpu']}x CPU"),
        ("flash <= 64 KB", r["flash"] <= 65536, f"{r['flash']} B"),
        ("static SRAM <= 3072 B", r["sram_static"] <= 3072, f"{r['sram_static']} B"),
    ]
    if prof:
        err = max(abs(prof["functions_vs_busy"] - 1), abs(prof["stages_vs_busy"] - 1))
        checks.append(("profiler attributed = busy within 1 %", err <= 0.01,
                       f"{100 * prof['functions_vs_busy']:.3f} % / "
                       f"{100 * prof['stages_vs_busy']:.3f} %"))
    for label, ok, got in checks:
        lines.append(f"    {'met ' if ok else 'MISS'}  {label:<40} {got}")
    if prof:
        lines.append(profile_tables(prof))
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--profile", action="store_true", help="profile tables of the HIL hover")
    a = ap.parse_args()
    missing = harness.toolchain_missing()
    if missing:
        print(f"AVR bench skipped: {missing}", file=sys.stderr)
        return 1
    r = measure(a.seconds, build=not a.no_build, profile=a.profile)
    print(json.dumps(r, indent=2) if a.json else table(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
