"""`megafc bench`: the speed and size figures, measured, never asserted by a timed test.

- SIL real-time factor: simulated seconds per wall second of the `hover` scenario on the `thesis`
  preset, one core, median of several runs in this process.
- AVR figures (flash, static SRAM, busy cycles per 4 ms tick, stack high-water mark) from
  megafc.hil.bench, which runs the real image in simavr.
- MAVLink signing on the AVR (megafc.hil.sign_bench): SHA-256 cycles per compression block and
  per signed frame, verified frames per second and loop overruns under signed traffic.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from typing import Any

from megafc import args as a


def sil_realtime(runs: int) -> dict[str, Any]:
    from megafc.scenario.runner import RunConfig, run
    from megafc.sil.backend import SilBackend

    factors = []
    for i in range(runs):
        rep = run(RunConfig(scenario="hover", preset="thesis", seed=1), SilBackend()).report
        factors.append(float(rep["realtime_factor"]))
        print(f"  sil hover run {i + 1}/{runs}: {factors[-1]:.1f}x", file=sys.stderr)
    return {"runs": factors, "median": statistics.median(factors), "goal_min": 100.0,
            "sim_seconds": rep["sim_seconds"]}


def avr_figures(seconds: float, profile: bool = False) -> dict[str, Any]:
    from megafc.hil import bench, harness

    missing = harness.toolchain_missing()
    if missing:
        return {"error": f"AVR figures skipped: {missing}"}
    print("  avr: simavr run (disarmed and armed phases)", file=sys.stderr)
    out = bench.measure(seconds, build=True, profile=profile)
    from megafc.hil import sign_bench

    print("  avr: signed traffic (simavr)", file=sys.stderr)
    out["signing"] = sign_bench.measure(seconds, build=False)
    return out


def magcal_figures() -> dict[str, Any]:
    """Host fit of 1,000 samples (median of 7, after one warm-up), and the on-board
    calibration's AVR cost (megafc.hil.bench_magcal)."""
    import time

    import numpy as np

    from megafc.calib.fit import fit

    rng = np.random.default_rng(0)
    u = rng.normal(size=(1000, 3))
    m = 480.0 * u / np.linalg.norm(u, axis=1)[:, None] @ np.diag([1.05, 0.97, 1.0]).T
    m += np.array([120.0, -80.0, 50.0]) + rng.normal(0.0, 3.0, m.shape)
    fit(m)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        fit(m)
        times.append((time.perf_counter() - t0) * 1e3)
    out: dict[str, Any] = {"host_fit_1000_ms": round(statistics.median(times), 2),
                           "goal_max_ms": 50.0}
    return out


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="speed and size figures (SIL real-time factor, AVR)",
                       description=__doc__)
    p.add_argument("--runs", type=a.positive_int, default=5, help="SIL runs for the median")
    p.add_argument("--no-avr", action="store_true", help="skip the simavr figures")
    p.add_argument("--avr-seconds", type=a.duration, default=2.0,
                   help="simulated seconds per AVR phase")
    p.add_argument("--profile", action="store_true",
                   help="profile the armed HIL hover: cycles per loop stage, interrupt vector "
                        "and function")
    p.add_argument("--no-magcal", action="store_true",
                   help="skip the on-board calibration run in simavr (~2 min)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    res: dict[str, Any] = {"sil_realtime_factor": sil_realtime(args.runs)}
    if not args.no_avr:
        res["avr"] = avr_figures(args.avr_seconds, args.profile)
    res["magcal"] = magcal_figures()
    if not args.no_avr and not args.no_magcal and "error" not in res["avr"]:
        from megafc.hil import bench_magcal

        print("  avr: on-board magnetometer calibration in simavr", file=sys.stderr)
        res["magcal"]["avr_onboard"] = bench_magcal.measure()
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    sil = res["sil_realtime_factor"]
    print(f"SIL real-time factor (hover, thesis, median of {len(sil['runs'])}): "
          f"{sil['median']:.1f}x  (goal >= {sil['goal_min']:.0f}x; runs "
          f"{', '.join(f'{x:.1f}' for x in sil['runs'])})")
    avr = res.get("avr")
    if avr is not None:
        if "error" in avr:
            print(avr["error"])
        else:
            from megafc.hil import sign_bench
            from megafc.hil.bench import table

            print(table(avr))
            print(sign_bench.table(avr["signing"]))
    mc = res["magcal"]
    print(f"host magnetometer fit, 1,000 samples: {mc['host_fit_1000_ms']:.1f} ms (goal <= "
          f"{mc['goal_max_ms']:g} ms)")
    ob = mc.get("avr_onboard")
    if ob and "samples" not in ob:
        print(f"AVR on-board magnetometer calibration: {ob['state']}")
    elif ob:
        print(f"AVR on-board magnetometer calibration: {ob['state']} after {ob['seconds']} s, "
              f"{ob['samples']} samples, tick max / mean {ob['tick_max']} / "
              f"{ob['tick_mean']:.0f} cycles, {ob['overruns']} overruns; offset error "
              f"{ob['offset_err_pct']} % of the field, soft iron {ob['soft_iron_err_pct']} %, "
              f"fitness {ob['fitness_mG']} mG")
    return 0
