"""`megafc magcal`: magnetometer hard- and soft-iron calibration.

  megafc magcal --connect URL [--apply] [--report F.json] [--plot F.png]   live, from the vehicle
  megafc magcal --from FILE [--report F.json] [--plot F.png]                offline: .tlog or CSV

Live: the RAW_IMU stream is raised to 50 Hz while you turn the vehicle slowly through every
orientation (nose up and down, on each side, upside down, each while turning it round); the
screen shows the share of the sphere's directions covered, a progress bar and which way to turn
next. A sample is kept only when it is at least --min-dist from every one kept before. It stops
when the coverage and the count are enough (or at --duration), fits, prints the result, and with
--apply writes MAG_OFS_*, MAG_SI_*, MAG_FIELD, reads them back, saves to EEPROM and checks that
the calibrated field (SCALED_IMU) has the fitted strength and SYS_STATUS reports the compass used.

Offline: a CSV whose first line names mx,my,mz (mG, body axes as RAW_IMU reports them) or a
MAVLink .tlog (RAW_IMU). The same fit and report.

Exit status: 0 accepted (and applied, with --apply), 1 refused or not applied (the reason is
printed and in the report; nothing is written to the vehicle), 2 usage error or no vehicle.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from megafc.calib import fit as calfit
from megafc.calib.samples import SampleError, load
from megafc.tools.gcs import mav

LIVE_MIN_DIST_MG = 15.0
LIVE_DONE_COVERAGE = 85.0
LIVE_DONE_SAMPLES = 300
LIVE_RATE_HZ = 50.0
MSG_RAW_IMU, MSG_SCALED_IMU = mav.MAVLINK_MSG_ID_RAW_IMU, mav.MAVLINK_MSG_ID_SCALED_IMU
SENSOR_MAG = mav.MAV_SYS_STATUS_SENSOR_3D_MAG
FACES = {(0, 1): "nose", (0, -1): "tail", (1, 1): "right side", (1, -1): "left side",
         (2, 1): "belly", (2, -1): "top"}


class Collector:
    """Live sample keeping and coverage (sectors around a running sphere centre)."""

    def __init__(self, min_dist: float) -> None:
        self.min_d2 = min_dist * min_dist
        self.buf = np.empty((8192, 3))
        self.n = 0
        self.offered = 0
        self.centre = np.zeros(3)
        self.radius = float("nan")
        self.visited = np.zeros(calfit.SECTORS, dtype=bool)
        self._centres = calfit.sector_centres()

    @property
    def samples(self) -> np.ndarray:
        return self.buf[: self.n]

    def offer(self, m: tuple[float, float, float]) -> bool:
        self.offered += 1
        v = np.asarray(m, dtype=float)
        if not np.isfinite(v).all() or self.n >= len(self.buf):
            return False
        if self.n:
            d = self.buf[: self.n] - v
            if np.einsum("ij,ij->i", d, d).min() < self.min_d2:
                return False
        self.buf[self.n] = v
        self.n += 1
        if self.n >= 30 and self.n % 10 == 0:
            self.centre, self.radius = calfit.fit_sphere(self.samples)
            self.visited[:] = False
            self.visited[calfit.sectors(self.samples - self.centre)] = True
        elif self.n >= 30:
            self.visited[calfit.sectors((v - self.centre)[None, :])] = True
        return True

    @property
    def coverage(self) -> float:
        return 100.0 * float(self.visited.mean()) if self.n >= 30 else 0.0

    def done(self) -> bool:
        return self.coverage >= LIVE_DONE_COVERAGE and self.n >= LIVE_DONE_SAMPLES

    def hint(self) -> str:
        """Which way to turn: the body axis nearest the emptiest direction, pointed along the
        field (north and, away from the equator, steeply down)."""
        if self.n < 30:
            return "turn the vehicle slowly in every direction"
        empty = ~self.visited
        if not empty.any():
            return "all directions covered: keep turning until the count is reached"
        seen = self._centres[self.visited]
        cand = self._centres[empty]
        if len(seen):
            far = cand[np.argmin((cand @ seen.T).max(axis=1))]
        else:
            far = cand[0]
        axis = int(np.argmax(np.abs(far)))
        face = FACES[(axis, 1 if far[axis] > 0 else -1)]
        return f"turn so the {face} points along the field (north and down), then roll around it"


def sector_map(visited: np.ndarray) -> str:
    """10 bands (top: field along the belly) x 8 octants."""
    rows = []
    for band in range(9, -1, -1):
        rows.append("".join("#" if visited[band * 8 + o] else "." for o in range(8)))
    return "\n".join(rows)


# ---- live ------------------------------------------------------------------------------------
def _set_interval(conn: Any, msgid: int, interval_us: float) -> None:
    conn.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, interval_us, timeout=1.0)


def collect_live(conn: Any, col: Collector, duration: float, show: bool) -> str:
    """Collects until done or duration; returns why it stopped."""
    _set_interval(conn, MSG_RAW_IMU, 1e6 / LIVE_RATE_HZ)
    end = time.monotonic() + duration
    why = "time limit"
    live = None
    if show:
        from rich.console import Console
        from rich.live import Live

        live = Live(console=Console(stderr=True), auto_refresh=False, transient=False)
        live.start()
    next_draw = 0.0
    try:
        while time.monotonic() < end:
            m = conn.recv(timeout=0.2)
            if m is not None and m.get_type() == "RAW_IMU":
                col.offer((m.xmag, m.ymag, m.zmag))
                if col.done():
                    why = "coverage and count reached"
                    break
            if live is not None and time.monotonic() >= next_draw:
                live.update(_screen(col, end - time.monotonic()), refresh=True)
                next_draw = time.monotonic() + 0.25
    finally:
        if live is not None:
            live.update(_screen(col, max(0.0, end - time.monotonic())), refresh=True)
            live.stop()
        _set_interval(conn, MSG_RAW_IMU, 0)  # back to the default rate
    return why


def _screen(col: Collector, left: float) -> Any:
    from rich.panel import Panel
    from rich.progress_bar import ProgressBar
    from rich.table import Table

    t = Table.grid(padding=(0, 2))
    t.add_column()
    t.add_column()
    bar = ProgressBar(total=100.0, completed=min(100.0, col.coverage), width=40)
    t.add_row("coverage", bar)
    t.add_row("", f"{col.coverage:5.1f} % of {calfit.SECTORS} sectors (need "
                  f"{LIVE_DONE_COVERAGE:g} %)")
    t.add_row("samples", f"{col.n} kept of {col.offered} (need {LIVE_DONE_SAMPLES})")
    if math.isfinite(col.radius):
        t.add_row("sphere", f"centre {np.round(col.centre, 0)} mG, radius {col.radius:.0f} mG")
    t.add_row("next", col.hint())
    t.add_row("sectors", sector_map(col.visited))
    t.add_row("time left", f"{left:.0f} s")
    return Panel(t, title="megafc magcal: turn the vehicle slowly through all orientations")


def apply_params(conn: Any, res: calfit.FitResult) -> dict[str, Any]:
    """Writes, reads back, saves, checks the calibrated field and SYS_STATUS. Raises nothing:
    the outcome is in the returned dict (ok False with a reason)."""
    from megafc.tools.params import ParamClient, ParamError

    pc = ParamClient(conn)
    out: dict[str, Any] = {"ok": False}
    want = res.params()
    try:
        for name, value in want.items():
            pc.set(name, value)
        back = {name: pc.get(name).value for name in want}
    except ParamError as e:
        out["reason"] = f"parameter write failed: {e}"
        return out
    bad = [n for n, v in want.items() if abs(back[n] - v) > 1e-5 * max(1.0, abs(v))]
    out["read_back"] = {n: round(v, 6) for n, v in back.items()}
    if bad:
        out["reason"] = f"read back differs: {', '.join(bad)}"
        return out
    saved, note = pc.save_eeprom()
    out["saved"] = saved
    if not saved:
        out["reason"] = f"EEPROM save failed: {note}"
        return out
    out["check"] = check_heading(conn, res.field_mG)
    out["ok"] = bool(out["check"]["ok"])
    if not out["ok"]:
        out["reason"] = out["check"]["reason"]
    return out


def check_heading(conn: Any, field_mg: float, seconds: float = 3.0) -> dict[str, Any]:
    """With the new calibration the calibrated field must have the fitted strength and the
    firmware must say it uses the magnetometer (SYS_STATUS enabled + healthy)."""
    _set_interval(conn, MSG_SCALED_IMU, 50_000)
    norms: list[float] = []
    yaws: list[float] = []
    status: Any = None
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = conn.recv(timeout=0.2)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "SCALED_IMU":
            norms.append(math.sqrt(m.xmag ** 2 + m.ymag ** 2 + m.zmag ** 2))
        elif kind == "ATTITUDE":
            yaws.append(math.degrees(m.yaw))
        elif kind == "SYS_STATUS":
            status = m
    _set_interval(conn, MSG_SCALED_IMU, 0)
    out: dict[str, Any] = {"ok": False}
    if not norms:
        out["reason"] = "no SCALED_IMU from the vehicle"
        return out
    ratio = float(np.median(norms)) / field_mg
    out["field_ratio"] = round(ratio, 4)
    out["heading_deg"] = round(yaws[-1], 2) if yaws else None
    used = status is not None and bool(status.onboard_control_sensors_enabled & SENSOR_MAG) \
        and bool(status.onboard_control_sensors_health & SENSOR_MAG)
    out["sys_status_mag_used"] = used
    if abs(ratio - 1.0) > 0.05:
        out["reason"] = f"calibrated field {ratio:.3f} x the fitted strength (want 1 +- 0.05)"
    elif not used:
        out["reason"] = "SYS_STATUS does not report the magnetometer enabled and healthy"
    else:
        out["ok"] = True
    return out


# ---- output ----------------------------------------------------------------------------------
def print_result(rep: dict[str, Any]) -> None:
    ok = rep["accepted"]
    print(f"magnetometer calibration: {'ACCEPTED' if ok else 'REFUSED'}")
    if not ok:
        print(f"  reason:        {rep.get('reason')}")
    print(f"  samples:       {rep['samples']}   coverage {rep['coverage_pct']:.0f} %")
    if rep.get("fitness_mG") is not None:
        o = rep["offset_mG"]
        print(f"  offset:        {o[0]:8.1f} {o[1]:8.1f} {o[2]:8.1f} mG")
        for i, row in enumerate(rep["soft_iron"]):
            label = "soft iron W:" if i == 0 else ""
            print(f"  {label:14s} {row[0]:8.4f} {row[1]:8.4f} {row[2]:8.4f}")
        print(f"  field:         {rep['field_mG']:.1f} mG")
        print(f"  fitness:       {rep['fitness_mG']:.2f} mG RMS residual")
    if "apply" in rep:
        a = rep["apply"]
        print(f"  applied:       {'yes, saved to EEPROM' if a['ok'] else 'NO: ' + a['reason']}")
        chk = a.get("check")
        if chk and "field_ratio" in chk:
            print(f"  check:         |m_cal| / field = {chk['field_ratio']:.3f}, heading "
                  f"{chk.get('heading_deg')} deg, compass used: {chk['sys_status_mag_used']}")


def run(args: argparse.Namespace) -> int:
    if bool(args.connect) == bool(args.source):
        print("megafc magcal: give exactly one of --connect URL or --from FILE", file=sys.stderr)
        return 2
    if args.apply and not args.connect:
        print("megafc magcal: --apply needs --connect", file=sys.stderr)
        return 2
    limits = calfit.Limits(max_fitness_mg=args.max_fitness)
    rep: dict[str, Any]
    m: np.ndarray
    if args.source:
        path = Path(args.source)
        if not path.is_file():
            print(f"megafc magcal: {path}: no such file", file=sys.stderr)
            return 2
        try:
            m = load(path)
        except SampleError as e:
            res = calfit.FitResult(False, f"unparsable input: {e}")
            m = np.zeros((0, 3))
        else:
            res = calfit.fit(m, limits, min_dist=args.min_dist)
        rep = {"source": str(path), "samples_read": len(m), **res.as_dict()}
    else:
        from megafc.tools.common import open_link

        conn = open_link(args)
        if conn is None:
            return 2  # no vehicle: like the other tools
        try:
            col = Collector(args.min_dist if args.min_dist > 0 else LIVE_MIN_DIST_MG)
            show = not args.json and not args.quiet and sys.stderr.isatty()
            if not show and not args.json:
                print(f"collecting for up to {args.duration:g} s: turn the vehicle",
                      file=sys.stderr)
            why = collect_live(conn, col, args.duration, show)
            m = col.samples.copy()
            res = calfit.fit(m, limits)
            rep = {"source": args.connect, "stopped": why, "samples_read": col.offered,
                   **res.as_dict()}
            if args.apply and res.accepted:
                rep["apply"] = apply_params(conn, res)
        finally:
            conn.close()
    if args.report:
        Path(args.report).write_text(json.dumps(rep, indent=2) + "\n")
    if args.plot and len(m):
        from megafc.calib.plot import plot_fit

        plot_fit(m, res, Path(args.plot))
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print_result(rep)
    ok = rep["accepted"] and rep.get("apply", {"ok": True})["ok"]
    return 0 if ok else 1


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("magcal", help="magnetometer hard/soft-iron calibration (live or file)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--connect", "-c", metavar="URL", help="vehicle link (live calibration)")
    p.add_argument("--from", dest="source", metavar="FILE", help=".tlog (RAW_IMU) or CSV mx,my,mz")
    p.add_argument("--timeout", type=float, default=10.0, help="wait for the first HEARTBEAT [s]")
    p.add_argument("--duration", type=float, default=180.0, help="live: longest collection [s]")
    p.add_argument("--apply", action="store_true",
                   help="live: write the result, read back, save to EEPROM, check")
    p.add_argument("--min-dist", type=float, default=0.0,
                   help=f"keep a sample only this far [mG] from every kept one (live default "
                        f"{LIVE_MIN_DIST_MG:g}, files 0: all)")
    p.add_argument("--max-fitness", type=float, default=calfit.FITNESS_MAX_MG,
                   help="refuse fits whose RMS residual exceeds this [mG]")
    p.add_argument("--report", metavar="FILE.json")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--quiet", action="store_true", help="live: no coverage screen")
    p.set_defaults(func=run)
