"""`megafc bench`: the speed and size figures, measured, never asserted by a timed test.

- SIL real-time factor: simulated seconds per wall second of the `hover` scenario on the `thesis`
  preset, one core, median of several runs in this process.
- AVR figures (flash, static SRAM, busy cycles per 4 ms tick, stack high-water mark) from
  sim_hil/bench.py, which runs the real image in simavr.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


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


def avr_figures() -> dict[str, Any] | None:
    script = ROOT / "sim_hil" / "bench.py"
    out = subprocess.run([sys.executable, str(script), "--json"], capture_output=True, text=True)
    if out.returncode != 0:
        print(out.stderr, file=sys.stderr)
        return {"error": f"sim_hil/bench.py failed ({out.returncode})"}
    return json.loads(out.stdout)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="speed and size figures (SIL real-time factor, AVR)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=5, help="SIL runs for the median")
    p.add_argument("--no-avr", action="store_true", help="skip the simavr figures")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    res: dict[str, Any] = {"sil_realtime_factor": sil_realtime(args.runs)}
    if not args.no_avr:
        res["avr"] = avr_figures()
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    sil = res["sil_realtime_factor"]
    print(f"SIL real-time factor (hover, thesis, median of {len(sil['runs'])}): "
          f"{sil['median']:.1f}x  (goal >= {sil['goal_min']:.0f}x; runs "
          f"{', '.join(f'{x:.1f}' for x in sil['runs'])})")
    if res.get("avr") is not None:
        print("AVR (simavr):")
        print(json.dumps(res["avr"], indent=2))
    return 0
