#!/usr/bin/env python3
"""AVR figures for `make bench`: flash and static SRAM (avr-size), loop busy cycles per 4 ms tick
(worst and mean of 64,000) and the stack high-water mark, measured in simavr by sim_hil.

Two phases, each >= 2 simulated seconds after boot and calibration, with a virtual MPU6050 on TWI
(400 kHz bus timing) and 50 Hz receiver pulses: DISARMED (sticks centred, throttle low) and ARMED
(after the stick gesture, throttle at 1400 us). Numbers are cycles measured by the harness:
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


def measure(seconds: float = 2.0, build: bool = True) -> dict[str, object]:
    if build:
        harness.build()
    size = harness.avr_size()
    out: dict[str, object] = {"flash": size["flash"], "flash_budget": 48 * 1024,
                              "sram_static": size["sram"], "sram_budget": 2048,
                              "data": size["data"], "bss": size["bss"],
                              "tick_budget": harness.FRAME_CYCLES}
    with harness.Hil() as h:
        _mpu6050(h)
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(6_000_000)  # boot + gyro calibration
        out["disarmed"] = _phase(h, seconds)
        h.rc(1500, 1500, 1000, 1000)
        h.run_us(1_000_000)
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
    for name in ("disarmed", "armed"):
        p = r[name]
        if not p:
            lines.append(f"    {name:<9} (did not arm)")
            continue
        lines.append(
            f"    {name:<9} {p['tick_max']:>8} / {p['tick_mean']:>8.0f}  {p['awake_max']:>8} / "
            f"{p['awake_mean']:>8.0f}   {p['overruns']} (fw {p['fw_overruns']}; fw busy max "
            f"{p['fw_busy_max']} mean {p['fw_busy_mean']:.0f})")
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
