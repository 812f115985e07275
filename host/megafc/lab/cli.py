"""`megafc lab`: thesis outer-loop controllers flown over MAVLink against the firmware (SIL).

One run: a controller on a trajectory, its report and a plot. `--compare`: every controller on
the trajectory, a Markdown and JSON table and one 3D plot of all paths.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from megafc import args as a
from megafc.lab import controllers, trajectory
from megafc.lab.feedback import FEEDBACK
from megafc.lab.runner import WINDS, LabConfig, LabError, fly

SCORES = ("position_rms_m", "position_max_m", "attitude_peak_deg", "thrust_saturation_pct")


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("lab", help="thesis trajectory controllers flown against the firmware",
                       description=__doc__)
    p.add_argument("--trajectory", default="helix", choices=trajectory.NAMES,
                   help="reference trajectory (default: %(default)s)")
    p.add_argument("--controller", default="lqg", choices=controllers.NAMES,
                   help="outer-loop controller (default: %(default)s)")
    p.add_argument("--compare", action="store_true", help="fly every controller")
    p.add_argument("--preset", default="thesis", choices=("thesis", "q450"),
                   help="vehicle (default: %(default)s)")
    p.add_argument("--wind", default="thesis", choices=WINDS, help="(default: %(default)s)")
    p.add_argument("--feedback", default="mocap", choices=tuple(FEEDBACK),
                   help="position feedback (default: %(default)s)")
    p.add_argument("--seed", type=a.seed, default=1, help="(default: %(default)s)")
    p.add_argument("--seeds", type=a.positive_int, default=1,
                   help="fly K seeds from --seed on and report mean and spread")
    p.add_argument("--jobs", type=a.positive_int, default=1, help="parallel runs (processes)")
    p.add_argument("--report", type=Path, help="write the JSON report (or table) here")
    p.add_argument("--table", type=Path, help="with --compare: write the Markdown table here")
    p.add_argument("--plot", type=Path, help="write a PNG of the paths here")
    p.add_argument("--json", action="store_true", help="print JSON instead of a summary")
    p.set_defaults(func=main)


def _fly(cfg: LabConfig) -> tuple[dict[str, object], object]:
    return fly(cfg)


def _summary(runs: list[dict[str, object]]) -> dict[str, object]:
    """Mean and spread over seeds of the scores; the single report when there is one run."""
    if len(runs) == 1:
        return runs[0]
    out: dict[str, object] = {k: runs[0][k] for k in ("trajectory", "controller", "preset",
                                                      "wind", "feedback", "backend")}
    out["seeds"] = [r["seed"] for r in runs]
    tot = np.array([r["position_rms_m"]["total"] for r in runs])  # type: ignore[index]
    out["position_rms_m"] = {"mean": float(tot.mean()), "std": float(tot.std()),
                             "min": float(tot.min()), "max": float(tot.max())}
    for k in SCORES[1:]:
        v = np.array([float(r[k]) for r in runs])  # type: ignore[arg-type]
        out[k] = {"mean": float(v.mean()), "std": float(v.std()), "max": float(v.max())}
    p95 = np.array([r["solve_ms"]["p95"] for r in runs])  # type: ignore[index]
    out["solve_ms_p95_max"] = float(p95.max())
    out["crashed"] = sum(bool(r["crashed"]) for r in runs)
    out["runs"] = runs
    return out


def _rms(rep: dict[str, object]) -> float:
    r = rep["position_rms_m"]
    return float(r["mean"] if "mean" in r else r["total"])  # type: ignore[index,operator]


def _row(rep: dict[str, object]) -> str:
    r = rep["position_rms_m"]
    if "mean" in r:  # type: ignore[operator]
        rms = f"{100 * r['mean']:.2f} ± {100 * r['std']:.2f}"  # type: ignore[index]
        mx = f"{100 * rep['position_max_m']['mean']:.1f}"  # type: ignore[index]
        solve = f"{rep['solve_ms_p95_max']:.2f}"
    else:
        rms = f"{100 * r['total']:.2f}"  # type: ignore[index]
        mx = f"{100 * float(rep['position_max_m']):.1f}"  # type: ignore[arg-type]
        solve = f"{rep['solve_ms']['p95']:.2f}"  # type: ignore[index]
    return f"| {rep['controller']} | {rms} | {mx} | {solve} |"


def main(args: argparse.Namespace) -> int:
    for path in (args.report, args.table, args.plot):
        if path is not None and not path.parent.exists():
            print(f"megafc lab: folder does not exist: {path.parent}", file=sys.stderr)
            return 2
    names = list(controllers.NAMES) if args.compare else [args.controller]
    cfgs = [LabConfig(args.trajectory, c, args.preset, args.wind, args.feedback, args.seed + k)
            for c in names for k in range(args.seeds)]
    results: list[tuple[dict[str, object], object]] = []
    try:
        if args.jobs > 1 and len(cfgs) > 1:
            with ProcessPoolExecutor(max_workers=args.jobs) as ex:
                for i, res in enumerate(ex.map(_fly, cfgs)):
                    _progress(i + 1, len(cfgs), cfgs[i], args.json)
                    results.append(res)
        else:
            for i, cfg in enumerate(cfgs):
                results.append(_fly(cfg))
                _progress(i + 1, len(cfgs), cfg, args.json)
    except LabError as e:
        print(f"megafc lab: {e}", file=sys.stderr)
        return 1
    per: dict[str, list[dict[str, object]]] = {}
    logs = {}
    for (rep, log), cfg in zip(results, cfgs, strict=True):
        per.setdefault(cfg.controller, []).append(rep)
        logs.setdefault(cfg.controller, log)
    summaries = [_summary(per[n]) for n in names]
    header = (f"{args.trajectory}, {args.preset}, wind {args.wind}, {args.feedback} feedback, "
              f"{args.seeds} seed(s) from {args.seed}")
    table = "\n".join([f"**{header}** (position in cm, solve time p95 in ms)", "",
                       "| controller | position RMS | max error | solve p95 |",
                       "| --- | --- | --- | --- |",
                       *(_row(s) for s in sorted(summaries, key=_rms))])
    doc: object = summaries[0] if len(summaries) == 1 else {"title": header, "table": summaries}
    if args.report is not None:
        args.report.write_text(json.dumps(doc, indent=2) + "\n")
    if args.table is not None:
        args.table.write_text(table + "\n")
    if args.plot is not None:
        from megafc.lab.plot import paths

        paths(logs, header, args.plot)  # type: ignore[arg-type]
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(table)
        crashed = [s["controller"] for s in summaries if s["crashed"]]
        if crashed:
            print(f"crashed: {', '.join(map(str, crashed))}")
    return 0 if not any(s["crashed"] for s in summaries) and all(
        math.isfinite(_rms(s)) for s in summaries) else 1


def _progress(done: int, total: int, cfg: LabConfig, quiet: bool) -> None:
    if not quiet:
        print(f"[{done}/{total}] {cfg.controller} on {cfg.trajectory}, seed {cfg.seed}",
              file=sys.stderr, flush=True)
