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
  fw     = the firmware's own fc.busy_max / fc.busy_mean (Timer5, 0.5 us = 8 cycles).
Run by `megafc bench` (or: python -m megafc.hil.bench [--json] [--seconds S] [--no-build]).
"""

from __future__ import annotations

import argparse
import json
import struct
import sys

from megafc.hil import harness


def _mpu6050(h: harness.Hil) -> None:
    h.i2c_dev(0x68)
    h.i2c_set(0x68, 0x75, bytes([0x68]))
    h.i2c_set(0x68, 0x3B, struct.pack(">7h", 0, 0, 4096, 0, 0, 0, 0))
    h.i2c_noise(0x68, 0x42)  # TEMP_OUT_L: not frozen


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
        "fw_busy_mean": round(h.fc_float("busy_mean") * 8, 1),
    }


def _flight(hover_s: float) -> dict[str, float]:
    """Per-tick harness statistics over the armed part of a HIL hover."""
    from megafc.hil.backend import HilBackend
    from megafc.scenario.runner import RunConfig, run

    acc: dict[str, object] = {}

    class Scored(HilBackend):
        """Harness statistics from the first armed tick to the first disarmed one after it
        (frame-aligned by the harness itself; resetting them per runner tick would cut ticks)."""

        def tick(self, now_us: int, *args: object) -> tuple[int, int, int, int]:
            esc = super().tick(now_us, *args)  # type: ignore[arg-type]
            armed = self.sample().armed
            h = self._hil()
            if armed and "start" not in acc:
                h.stats_reset()
                acc["start"] = now_us
            elif not armed and "start" in acc and "stats" not in acc:
                acc["stats"] = h.stats()
                acc["heading"] = h.fc_uint("compass.hdg.accepted")
            return esc

    backend = Scored()
    # Calibrated compass: the heading fusion runs in the measured ticks as it does on a board.
    from megafc.plant.sensors import MagConfig
    from megafc.scenario.handheld import calibration_params, true_calibration

    params = calibration_params(true_calibration(MagConfig()))
    try:
        rep = run(RunConfig(scenario="hover", duration=hover_s, params=params),
                  backend).report  # MPU9250
    finally:
        backend.close()
    st: dict[str, str] = acc.get("stats") or {}  # type: ignore[assignment]
    if not st:
        raise RuntimeError(f"HIL hover did not arm and disarm: {rep['final_state']}")
    return {"ticks": int(st["ticks"]), "tick_max": int(st["tick_max"]),
            "tick_mean": float(st["tick_mean"]), "awake_max": int(st["awake_max"]),
            "awake_mean": float(st["awake_mean"]), "overruns": int(st["overruns"]),
            "fw_overruns": int(rep["loop_overruns"]), "final_state": rep["final_state"],
            "heading_samples": int(acc.get("heading", 0))}  # type: ignore[call-overload]


def measure(seconds: float = 2.0, build: bool = True, hover_s: float = 4.0
            ) -> dict[str, object]:
    if build:
        harness.build()
    size = harness.avr_size()
    out: dict[str, object] = {"flash": size["flash"], "flash_budget": 64 * 1024,
                              "sram_static": size["sram"], "sram_budget": 3072,
                              "data": size["data"], "bss": size["bss"],
                              "tick_budget": harness.FRAME_CYCLES}
    with harness.Hil() as h:
        _mpu6050(h)
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(6_000_000)  # boot + gyro calibration
        out["disarmed"] = _phase(h, seconds)
        h.rc(1500, 1500, 1000, 1000)
        h.run_us(1_300_000)  # the gesture held past ARM_HOLD
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(1_000_000)
        armed = h.fc_uint("arm.state") == 2
        h.rc(1500, 1500, 1400, 1500)
        h.run_us(200_000)
        out["armed"] = _phase(h, seconds) if armed else None
        st = h.stats()
        out["stack_sp"] = int(st["stack_sp"])
        out["stack_paint"] = int(st["stack_paint"])
        out["sram_free_min"] = 8192 - size["sram"] - int(st["stack_sp"])
        out["resets"] = int(st["resets"])
    out["flight"] = _flight(hover_s)
    return out


def table(r: dict[str, object]) -> str:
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
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--no-build", action="store_true")
    a = ap.parse_args()
    missing = harness.toolchain_missing()
    if missing:
        print(f"AVR bench skipped: {missing}", file=sys.stderr)
        return 1
    r = measure(a.seconds, build=not a.no_build)
    print(json.dumps(r, indent=2) if a.json else table(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
