"""`megafc faults`: fly the fault scenarios and print one line per scenario and preset.

The table (or `--json`, a list of the rows) is what a firmware change is judged by: crashed,
touchdown speed, motors-off time after touchdown, final state, the firmware's detection time
and the climb above the altitude of the fault. Each row is printed as its flight ends.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from megafc.scenario import scenarios

COLUMNS = ("scenario", "preset", "crashed", "touchdown m/s", "off s", "detected ms", "climb m",
           "detected by", "final state")


EMPTY = ("scenario", "preset", "crashed", "touchdown_speed_mps", "motors_off_after_touchdown_s",
         "detected_ms", "max_alt_above_injection_m", "detected_by", "final_state")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("faults", help="fly the fault scenarios, one summary line each",
                       description=__doc__)
    p.add_argument("--scenario", nargs="+", choices=scenarios.FAULTS, default=scenarios.FAULTS,
                   metavar="NAME", help=f"default: all ({', '.join(scenarios.FAULTS)})")
    p.add_argument("--preset", nargs="+", choices=("thesis", "q450"),
                   default=["thesis", "q450"])
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--soc", type=float, metavar="0..1", help="battery charge at the start")
    p.add_argument("--backend", choices=("sil", "hil"), default="sil")
    p.add_argument("--json", action="store_true", help="print the rows as JSON at the end")
    p.set_defaults(func=main)


def row(rep: dict[str, Any]) -> dict[str, Any]:
    faults = rep.get("faults") or [{}]
    f = faults[-1] if rep["scenario"] == "rx-loss-offboard" else faults[0]
    return {"scenario": rep["scenario"], "preset": rep["preset"], "crashed": rep["crashed"],
            "touchdown_speed_mps": rep.get("touchdown_speed_mps"),
            "motors_off_after_touchdown_s": rep.get("motors_off_after_touchdown_s"),
            "detected_ms": f.get("detected_ms"), "detected_by": f.get("detected_by"),
            "max_alt_above_injection_m": rep.get("max_alt_above_injection_m"),
            "final_state": rep["final_state"]}


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def _line(r: dict[str, Any]) -> str:
    cells = (r["scenario"], r["preset"], r["crashed"], r["touchdown_speed_mps"],
             r["motors_off_after_touchdown_s"], r["detected_ms"], r["max_alt_above_injection_m"],
             r["detected_by"], r["final_state"])
    widths = (17, 6, 7, 13, 5, 11, 7, 30, 0)
    return "  ".join(f"{_cell(c):<{w}}" for c, w in zip(cells, widths, strict=True)).rstrip()


def main(args: argparse.Namespace) -> int:
    from megafc.scenario.backend import FaultUnsupported
    from megafc.scenario.runner import RunConfig, run

    rows = []
    out = sys.stderr if args.json else sys.stdout
    print(_line(dict(zip(EMPTY, COLUMNS, strict=True))), file=out, flush=True)
    for name in args.scenario:
        for preset in args.preset:
            backend = _backend(args.backend)
            cfg = RunConfig(scenario=name, preset=preset, seed=args.seed, soc=args.soc)
            try:
                r = row(run(cfg, backend).report)
            except FaultUnsupported as e:
                r = {k: None for k in EMPTY} | {"scenario": name, "preset": preset,
                                                 "final_state": f"not run: {e}"}
            finally:
                backend.close()
            rows.append(r)
            print(_line(r), file=out, flush=True)
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


def _backend(kind: str) -> Any:
    if kind == "hil":
        from megafc.hil.backend import HilBackend

        return HilBackend()
    from megafc.sil.backend import SilBackend

    return SilBackend()
