"""`megafc sil`: fly a scenario against the native firmware build, or serve it over MAVLink."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from megafc.scenario import scenarios


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name.strip().upper(), float(value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"{name}: {value!r} is not a number") from e


def add_flight_args(p: argparse.ArgumentParser, imu_default: str = "mpu9250") -> None:
    """Arguments every scenario backend shares (sil here, hil in megafc.hil.cli)."""
    p.add_argument("--scenario", default="hover", choices=scenarios.NAMES)
    p.add_argument("--preset", default="thesis", choices=("thesis", "q450"))
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--duration", type=float, help="length of the main phase [s]")
    p.add_argument("--frame", choices=("x", "plus"), help="airframe (default: the preset's)")
    p.add_argument("--imu", default=imu_default, choices=("mpu9250", "mpu6050"))
    p.add_argument("--soc", type=float, metavar="0..1",
                   help="battery state of charge at the start (default: the scenario's)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="firmware parameter for this flight (repeatable)")
    p.add_argument("--report", type=Path, help="write the JSON report here")
    p.add_argument("--plot", type=Path, help="write the PNG plot here")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--mag-distortion", type=Path, metavar="FILE.json",
                   help='magnetometer distortion {"hard_iron_ut": [3], "soft_iron": [[3]x3]}')
    p.add_argument("--mag-seed", type=int, metavar="N",
                   help="random magnetometer distortion from this seed")
    p.add_argument("--mag-cal", type=Path, metavar="REPORT.json",
                   help="fly with the calibration of a `megafc magcal` report")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sil", help="software-in-the-loop flight or MAVLink server",
                       description=__doc__)
    add_flight_args(p)
    p.add_argument("--serve", metavar="URL",
                   help="keep a simulated vehicle alive and serve its MAVLink link "
                        "(e.g. tcp:127.0.0.1:5760)")
    speed = p.add_mutually_exclusive_group()
    speed.add_argument("--realtime", action="store_true", help="with --serve: run at 1x")
    speed.add_argument("--speedup", type=float, help="with --serve: run at this multiple")
    # telemetry owner (megafc.sil.serve): who holds the sticks while serving
    p.add_argument("--pilot", choices=("idle", "scenario", "accelcal"), default="idle",
                   help="with --serve: idle sticks (arm by command), fly --scenario once, or "
                        "accelcal: rest the vehicle in each position the accelerometer "
                        "calibration asks for")
    p.set_defaults(func=main)


def progress_printer(name: str, quiet: bool) -> object:
    if quiet or not sys.stderr.isatty():
        return None

    def show(t: float, total: float) -> None:
        frac = min(1.0, t / total) if total > 0 else 1.0
        bar = "#" * int(frac * 30)
        print(f"\r[{name}] {bar:<30} {t:6.1f}/{total:.0f} s sim", end="", file=sys.stderr,
              flush=True)

    return show


def fly(args: argparse.Namespace, backend: object) -> int:
    from megafc.scenario import handheld
    from megafc.scenario.backend import FaultUnsupported
    from megafc.scenario.report import summary_table, write_json
    from megafc.scenario.runner import RunConfig, run

    if args.scenario == "magcal":
        print("megafc sil: the magcal scenario is a vehicle turned by hand for a ground station: "
              "use it with --serve URL and run `megafc magcal --connect URL`", file=sys.stderr)
        return 2
    params = dict(args.param)
    mag = None
    if args.mag_distortion is not None or args.mag_seed is not None:
        from megafc.plant.sensors import SensorConfig

        mag = handheld.distortion(SensorConfig().mag, args.mag_distortion, args.mag_seed)
    if args.mag_cal is not None:
        params = {**handheld.report_params(args.mag_cal), **params}
    cfg = RunConfig(scenario=args.scenario, preset=args.preset, seed=args.seed,
                    duration=args.duration, imu=args.imu, frame=args.frame,
                    params=params, mag=mag, soc=args.soc)
    show = progress_printer(args.scenario, args.quiet)
    try:
        result = run(cfg, backend, progress=show)  # type: ignore[arg-type]
    except FaultUnsupported as e:
        print(e, file=sys.stderr)
        return 2
    if show is not None:
        print(file=sys.stderr)
    rep = result.report
    if args.report:
        write_json(rep, args.report)
    if args.plot:
        from megafc.scenario.plot import plot_flight

        plot_flight(result.log, rep, args.plot)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(summary_table(rep))
        for label, path in (("report", args.report), ("plot", args.plot)):
            if path:
                print(f"{label}: {path}")
    if "faults" in rep:
        return 0  # a fault scenario's outcome, crash or not, is what its report records
    return 0 if rep["armed"] and not rep["crashed"] else 1


def main(args: argparse.Namespace) -> int:
    if args.serve:
        from megafc.sil.serve import serve_main

        return serve_main(args)
    from megafc.sil.backend import SilBackend

    return fly(args, SilBackend())
