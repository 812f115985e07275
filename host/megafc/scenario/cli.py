"""The flight command line both backends share (`megafc sil`, `megafc hil`): the scenario
options with their checks, the serving options, and the flight itself with its summary, report
and plot. Every user error is an argparse error or a UsageError: one line, exit status 2."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from megafc import args as a
from megafc.plant.vehicle import PRESETS
from megafc.scenario import scenarios

if TYPE_CHECKING:
    from megafc.scenario.backend import FirmwareBackend

IMUS = ("mpu9250", "mpu6050")


def flight_param(text: str) -> tuple[str, float]:
    """NAME=VALUE for --param, checked against the firmware's own parameter table."""
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {a.ascii_text(text)!r}")
    name = a.param_name(name)
    try:
        x = a.float32(value)
    except argparse.ArgumentTypeError as e:
        raise argparse.ArgumentTypeError(f"{name}: {e}") from None
    why = firmware_param_check(name, x)
    if why:
        raise argparse.ArgumentTypeError(why)
    return name, x


def firmware_param_check(name: str, value: float) -> str:
    """Why the firmware's table refuses NAME=value ("" when it accepts it)."""
    from megafc._fc import ffi, lib

    idx = lib.param_find(name.encode())
    if idx < 0:
        return f"{name}: no such parameter"
    r = lib.param_check(idx, value)
    if r == lib.PARAM_OK:
        return ""
    why = ffi.string(lib.param_result_str(r)).decode()
    if r == lib.PARAM_ERR_RANGE:
        why += f" {lib.param_min(idx):g}..{lib.param_max(idx):g}"
    return f"{name}={value:g} refused: {why}"


def add_flight_args(p: argparse.ArgumentParser, imu_default: str = "mpu9250") -> None:
    """Arguments every scenario backend shares (megafc sil, megafc hil)."""
    p.add_argument("--scenario", default="hover", choices=scenarios.NAMES, metavar="NAME",
                   help=a.choices_help("scripted flight", scenarios.NAMES))
    p.add_argument("--preset", default="thesis", choices=tuple(PRESETS), metavar="NAME",
                   help=a.choices_help("vehicle", tuple(PRESETS)))
    p.add_argument("--seed", type=a.seed, default=1,
                   help="seed of the gusts and the sensor noise, 0..2^32-1")
    p.add_argument("--duration", type=a.duration, metavar="S",
                   help="length of the main phase [s] (default: the scenario's)")
    p.add_argument("--frame", choices=("x", "plus"), help="airframe (default: the preset's)")
    p.add_argument("--imu", default=imu_default, choices=IMUS, metavar="CHIP",
                   help=a.choices_help("IMU on the bus", IMUS))
    p.add_argument("--soc", type=a.bounded_float(0.0, 1.0, what="state of charge"),
                   metavar="0..1",
                   help="battery state of charge at the start (default: the scenario's)")
    p.add_argument("--param", type=flight_param, action="append", default=[],
                   metavar="NAME=VALUE", help="firmware parameter for this flight (repeatable)")
    p.add_argument("--report", type=a.output_file, metavar="FILE.json",
                   help="write the JSON report here")
    p.add_argument("--plot", type=a.output_file, metavar="FILE.png",
                   help="write the PNG plot here")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--mag-distortion", type=a.input_file, metavar="FILE.json",
                   help='magnetometer distortion {"hard_iron_ut": [3], "soft_iron": [[3]x3]}')
    p.add_argument("--mag-seed", type=a.seed, metavar="N",
                   help="random magnetometer distortion from this seed")
    p.add_argument("--mag-cal", type=a.input_file, metavar="REPORT.json",
                   help="fly with the calibration of a megafc magcal report")


def add_serve_args(p: argparse.ArgumentParser) -> None:
    """`--serve URL` and its options: the backend's UART as a MAVLink link (megafc.sil.serve)."""
    serve = p.add_argument_group("serving (with --serve)")
    serve.add_argument("--serve", metavar="URL", type=serve_url,
                       help="keep a simulated vehicle alive and serve its MAVLink link on a "
                            "TCP port (e.g. tcp:127.0.0.1:5760)")
    serve.add_argument("--out", metavar="udp:HOST:PORT", type=udp_url, action="append",
                       default=[], help="also send the link to this UDP address and take "
                                        "its replies (QGroundControl: udp:127.0.0.1:14550; "
                                        "repeatable)")
    speed = serve.add_mutually_exclusive_group()
    speed.add_argument("--realtime", action="store_true",
                       help="run at 1x real time (the default when serving)")
    speed.add_argument("--speedup", type=a.speedup, metavar="X",
                       help="run at X times real time (0: as fast as possible)")
    serve.add_argument("--pilot", choices=("idle", "scenario", "accelcal"), default="idle",
                       help="who holds the sticks: idle sticks (arm by command, fly by RC "
                            "override), the --scenario script, once, or accelcal: rest the "
                            "vehicle in each position the accelerometer calibration asks for")
    serve.add_argument("--start-now", action="store_true",
                       help="with --pilot scenario: fly at once instead of waiting for the "
                            "first client")


def serve_url(text: str) -> str:
    from megafc.sil.serve import parse_tcp_url

    try:
        parse_tcp_url(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def udp_url(text: str) -> str:
    from megafc.sil.serve import parse_udp_url

    try:
        parse_udp_url(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def progress_printer(name: str, quiet: bool) -> Callable[[float, float], None] | None:
    if quiet or not sys.stderr.isatty():
        return None

    def show(t: float, total: float) -> None:
        frac = min(1.0, t / total) if total > 0 else 1.0
        bar = "#" * int(frac * 30)
        print(f"\r[{name}] {bar:<30} {t:6.1f}/{total:.0f} s sim", end="", file=sys.stderr,
              flush=True)

    return show


def fly(args: argparse.Namespace, backend: FirmwareBackend) -> int:
    from megafc.scenario import handheld
    from megafc.scenario.backend import FaultUnsupported
    from megafc.scenario.report import summary_table, write_json
    from megafc.scenario.runner import RunConfig, run

    if args.scenario == "magcal":
        raise a.UsageError("the magcal scenario is a vehicle turned by hand for a ground "
                           "station: use it with --serve URL and run megafc magcal --connect URL")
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
        result = run(cfg, backend, progress=show)
    except FaultUnsupported as e:  # a fault this backend cannot inject: a user error
        raise a.UsageError(str(e)) from None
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


def check_serve_options(args: argparse.Namespace) -> None:
    """Options that only mean something with --serve (user errors without it)."""
    if args.serve:
        if args.start_now and args.pilot != "scenario":
            raise a.UsageError("--start-now needs --pilot scenario")
        flight_only = [opt for opt, on in (("--report", args.report), ("--plot", args.plot),
                                           ("--json", args.json)) if on]
        if flight_only:
            raise a.UsageError(f"{', '.join(flight_only)} only for a flight, not with --serve")
        if args.duration is not None and args.pilot != "scenario":
            raise a.UsageError("--duration with --serve needs --pilot scenario (the server "
                               "runs until stopped)")
        return
    given = [opt for opt, on in (("--realtime", args.realtime),
                                 ("--speedup", args.speedup is not None),
                                 ("--out", bool(args.out)),
                                 ("--pilot", args.pilot != "idle"),
                                 ("--start-now", args.start_now)) if on]
    if given:
        raise a.UsageError(f"{', '.join(given)} only with --serve URL")


