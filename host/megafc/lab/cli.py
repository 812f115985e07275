"""`megafc lab`: thesis outer-loop controllers flown over MAVLink against the firmware (SIL).

One run: a controller on a trajectory, its report and a plot. `--compare`: every controller on
the trajectory (or those of `--controllers`), a Markdown and JSON table and one 3D plot of all
paths. `--estimators`: one flight's sensor stream through the firmware's complementary filter,
Madgwick and Madgwick + EKF (thesis Table 5.2). `--connect URL`: fly a MAVLink server
(`megafc sil --serve`, `megafc hil --serve`) instead of the in-process SIL.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from megafc import args as a
from megafc.lab import controllers, trajectory
from megafc.lab.controllers.mpc import SolverMissing, have_osqp
from megafc.lab.feedback import FEEDBACK
from megafc.lab.runner import WINDS, LabConfig, LabError, LabLog, fly

SCORES = ("position_rms_m", "position_max_m", "attitude_peak_deg", "thrust_saturation_pct")
Report = dict[str, Any]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("lab", help="thesis trajectory controllers flown against the firmware",
                       description=__doc__)
    p.add_argument("--trajectory", default="helix", choices=trajectory.NAMES,
                   help="reference trajectory (default: %(default)s)")
    p.add_argument("--controller", default="lqg", choices=controllers.NAMES,
                   help="outer-loop controller (default: %(default)s)")
    p.add_argument("--compare", action="store_true", help="fly every controller")
    p.add_argument("--controllers", type=_names,
                   help="with --compare: only these (comma-separated)")
    p.add_argument("--estimators", action="store_true",
                   help="compare the attitude observers on one flight's sensor stream")
    p.add_argument("--preset", default="thesis", choices=("thesis", "q450"),
                   help="vehicle (default: %(default)s)")
    p.add_argument("--wind", default="thesis", choices=WINDS, help="(default: %(default)s)")
    p.add_argument("--feedback", default="mocap", choices=FEEDBACK,
                   help="position feedback (default: %(default)s)")
    p.add_argument("--mpc-solver", default="osqp", choices=controllers.MPC_SOLVERS,
                   help="QP solver of the mpc controller (default: %(default)s; numpy is the "
                        "built-in active-set solver)")
    p.add_argument("--connect", metavar="URL",
                   help="fly a MAVLink server (tcp:HOST:PORT of megafc sil/hil --serve) "
                        "instead of the in-process SIL; its own wind and vehicle apply")
    p.add_argument("--seed", type=a.seed, default=1, help="(default: %(default)s)")
    p.add_argument("--seeds", type=a.positive_int, default=1,
                   help="fly K seeds from --seed on and report mean and spread")
    p.add_argument("--jobs", type=a.positive_int, default=1, help="parallel runs (processes)")
    p.add_argument("--report", type=Path, help="write the JSON report (or table) here")
    p.add_argument("--table", type=Path, help="with --compare: write the Markdown table here")
    p.add_argument("--plot", type=Path, help="write a PNG of the paths here")
    p.add_argument("--json", action="store_true", help="print JSON instead of a summary")
    p.set_defaults(func=main)


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in controllers.NAMES]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller(s) {', '.join(bad) or text!r} (one of "
            f"{', '.join(controllers.NAMES)})")
    return names


def _fly(cfg: LabConfig) -> tuple[Report, LabLog]:
    return fly(cfg)


def _stats(v: np.ndarray) -> dict[str, float]:
    return {"mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()),
            "max": float(v.max())}


def _summary(runs: list[Report]) -> Report:
    """Mean, spread and range over seeds of the scores; the single report when there is one."""
    if len(runs) == 1:
        return runs[0]
    out: Report = {k: runs[0][k] for k in ("trajectory", "controller", "preset", "wind",
                                           "feedback", "backend")}
    out["seeds"] = [r["seed"] for r in runs]
    out["position_rms_m"] = _stats(np.array([r["position_rms_m"]["total"] for r in runs]))
    for k in SCORES[1:]:
        out[k] = _stats(np.array([float(r[k]) for r in runs]))
    out["solve_ms_p95_max"] = float(max(r["solve_ms"]["p95"] for r in runs))
    out["crashed"] = sum(bool(r["crashed"]) for r in runs)
    out["realtime_factor"] = _stats(np.array([float(r["realtime_factor"]) for r in runs]))
    lab_share = [r.get("lab_over_lockstep") for r in runs]
    if all(x is not None for x in lab_share):
        out["lab_over_lockstep"] = _stats(np.array(lab_share, float))
    if "landing" in runs[0]:
        ok = [bool(r["landing"]["success"]) for r in runs]
        out["landing_success_pct"] = 100.0 * sum(ok) / len(ok)
        miss = np.array([r["landing"].get("miss_m", math.nan) for r in runs], float)
        out["landing_miss_m"] = _stats(miss)
    out["runs"] = runs
    return out


def _rms(rep: Report) -> float:
    r = rep["position_rms_m"]
    return float(r["mean"] if "mean" in r else r["total"])


def _row(rep: Report) -> str:
    r = rep["position_rms_m"]
    if "mean" in r:
        rms = f"{100 * r['mean']:.2f} ± {100 * r['std']:.2f}"
        rng = f"{100 * r['min']:.2f}-{100 * r['max']:.2f}"
        mx = f"{100 * rep['position_max_m']['max']:.1f}"
        solve = f"{rep['solve_ms_p95_max']:.2f}"
    else:
        rms = f"{100 * r['total']:.2f}"
        rng = rms
        mx = f"{100 * float(rep['position_max_m']):.1f}"
        solve = f"{rep['solve_ms']['p95']:.2f}"
    land = ""
    if "landing_success_pct" in rep:
        land = f" {rep['landing_success_pct']:.0f} % |"
    elif "landing" in rep:
        land = f" {'yes' if rep['landing']['success'] else 'no'} |"
    return f"| {rep['controller']} | {rms} | {rng} | {mx} | {solve} |{land}"


def _check(args: argparse.Namespace) -> str | None:
    """A user error (one line) or None, before any flight starts."""
    for path in (args.report, args.table, args.plot):
        if path is not None and not path.parent.exists():
            return f"folder does not exist: {path.parent}"
    wants_mpc = (args.compare and (args.controllers is None or "mpc" in args.controllers)) or \
        (not args.compare and args.controller == "mpc")
    if wants_mpc and args.mpc_solver == "osqp" and not have_osqp() and \
            not (args.compare and args.controllers is None):
        return ("the mpc controller needs OSQP: pip install -e 'host[lab]' (or use the "
                "built-in solver: --mpc-solver numpy)")
    if args.connect is not None:
        if not args.connect.startswith(("tcp:", "udp:", "udpin:", "udpout:", "/dev/")):
            return f"--connect: expected tcp:HOST:PORT, udp:HOST:PORT or a serial port, " \
                   f"got {args.connect!r}"
        if args.feedback == "gps-ekf":
            return "--connect flies on the server's truth frames: --feedback gps-ekf needs " \
                   "the sensor registers of an in-process flight"
        if args.seeds > 1 or args.compare or args.estimators:
            return "--connect flies one controller once (no --seeds, --compare, --estimators)"
    if args.estimators and args.compare:
        return "--estimators and --compare do not go together"
    return None


def main(args: argparse.Namespace) -> int:
    err = _check(args)
    if err is not None:
        print(f"megafc lab: {err}", file=sys.stderr)
        return 2
    if args.estimators:
        return _estimators(args)
    if args.compare:
        names = list(args.controllers or controllers.NAMES)
        if "mpc" in names and args.mpc_solver == "osqp" and not have_osqp():
            names.remove("mpc")
            print("megafc lab: mpc left out (OSQP is not installed: pip install -e "
                  "'host[lab]', or --mpc-solver numpy)", file=sys.stderr)
    else:
        names = [args.controller]
    cfgs = [LabConfig(args.trajectory, c, args.preset, args.wind, args.feedback, args.seed + k,
                      connect=args.connect, mpc_solver=args.mpc_solver)
            for c in names for k in range(args.seeds)]
    results: list[tuple[Report, LabLog]] = []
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
    except (LabError, SolverMissing, OSError, ConnectionError) as e:
        print(f"megafc lab: {e}", file=sys.stderr)
        return 1
    per: dict[str, list[Report]] = {}
    logs: dict[str, LabLog] = {}
    for (rep, log), cfg in zip(results, cfgs, strict=True):
        per.setdefault(cfg.controller, []).append(rep)
        logs.setdefault(cfg.controller, log)
    summaries = [_summary(per[n]) for n in names]
    header = (f"{args.trajectory}, {args.preset}, wind {args.wind}, {args.feedback} feedback, "
              f"{args.seeds} seed(s) from {args.seed}")
    land_col = args.trajectory == "landing"
    table = "\n".join([
        f"**{header}** (position in cm, solve time p95 in ms)", "",
        "| controller | position RMS | RMS range | max error | solve p95 |"
        + (" landed |" if land_col else ""),
        "| --- | --- | --- | --- | --- |" + (" --- |" if land_col else ""),
        *(_row(s) for s in sorted(summaries, key=_rms))])
    doc: object = summaries[0] if len(summaries) == 1 else {"title": header, "table": summaries}
    if args.report is not None:
        args.report.write_text(json.dumps(doc, indent=2) + "\n")
    if args.table is not None:
        args.table.write_text(table + "\n")
    if args.plot is not None:
        from megafc.lab.plot import paths

        paths(logs, header, args.plot, trajectory.build(args.trajectory))
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(table)
        print(_speed(results))
        crashed = [s["controller"] for s in summaries if s["crashed"]]
        if crashed:
            print(f"crashed: {', '.join(map(str, crashed))}")
    return 0 if not any(s["crashed"] for s in summaries) and all(
        math.isfinite(_rms(s)) for s in summaries) else 1


def _estimators(args: argparse.Namespace) -> int:
    from megafc.lab import estimators
    from megafc.lab.runner import BOOT_S

    cfg = LabConfig(args.trajectory, args.controller, args.preset, args.wind, args.feedback,
                    args.seed, mpc_solver=args.mpc_solver, record_imu=True)
    try:
        rep, log = fly(cfg)
    except (LabError, SolverMissing) as e:
        print(f"megafc lab: {e}", file=sys.stderr)
        return 1
    assert log.imu is not None
    errors = estimators.compare(log.imu, BOOT_S - 0.5)
    doc = {"trajectory": args.trajectory, "controller": args.controller, "seed": args.seed,
           "wind": args.wind, "airborne_s": sum(log.imu.airborne) * 0.004,
           "mean_abs_error_deg": errors}
    rows = [f"| {name} | {e['roll']:.2f} | {e['pitch']:.2f} | {e['yaw']:.2f} | {e['max']:.2f} |"
            for name, e in errors.items()]
    table = "\n".join([f"**attitude observers on {args.trajectory} ({args.controller}, seed "
                       f"{args.seed}, wind {args.wind})**: mean absolute error in degrees, "
                       "airborne", "", "| observer | roll | pitch | yaw | max |",
                       "| --- | --- | --- | --- | --- |", *rows])
    if args.report is not None:
        args.report.write_text(json.dumps(doc, indent=2) + "\n")
    print(json.dumps(doc, indent=2) if args.json else table)
    return 0 if not rep["crashed"] else 1


def _speed(results: list[tuple[Report, LabLog]]) -> str:
    """The runs' real-time factors, and the lockstep's inside them (the machine's speed swings:
    the ratio is the lab's own cost)."""
    rt = np.array([float(r["realtime_factor"]) for r, _ in results])
    line = f"real time: {np.median(rt):.1f}x median ({rt.min():.1f}-{rt.max():.1f}x) per run"
    share = [r.get("lab_over_lockstep") for r, _ in results]
    if share and all(x is not None for x in share):
        lock = np.array([float(r["lockstep_realtime_factor"]) for r, _ in results])
        line += (f"; the plant + firmware lockstep alone {np.median(lock):.1f}x, the flight kept "
                 f"{np.median(np.array(share, float)):.2f} of it")
    return line


def _progress(done: int, total: int, cfg: LabConfig, quiet: bool) -> None:
    if not quiet:
        print(f"[{done}/{total}] {cfg.controller} on {cfg.trajectory}, seed {cfg.seed}",
              file=sys.stderr, flush=True)
