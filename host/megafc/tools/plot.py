"""`megafc plot FILE.tlog --out FILE.png`: attitude, rates, RC, ESC pulses, battery and load of
a recorded flight (any .tlog: megafc telemetry --log, MAVProxy, Mission Planner)."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")


def read_tlog(path: Path) -> dict[str, list[tuple[float, Any]]]:
    from pymavlink import mavutil

    series: dict[str, list[tuple[float, Any]]] = defaultdict(list)
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    wanted = ["ATTITUDE", "RC_CHANNELS", "SERVO_OUTPUT_RAW", "SYS_STATUS", "HEARTBEAT",
              "STATUSTEXT"]
    while True:
        m = log.recv_match(type=wanted)
        if m is None:
            break
        if m.get_srcComponent() != 1:
            continue
        series[m.get_type()].append((float(m._timestamp), m))
    return series


def plot(path: Path, out: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = read_tlog(path)
    if not s.get("ATTITUDE"):
        print(f"megafc plot: no ATTITUDE messages in {path}", file=sys.stderr)
        return 1
    t0 = min(v[0][0] for v in s.values() if v)

    def col(name: str, fields: list[str], scale: float = 1.0) -> tuple[list[float], list[list]]:
        rows = s.get(name, [])
        ts = [t - t0 for t, _ in rows]
        return ts, [[getattr(m, f) * scale for _, m in rows] for f in fields]

    fig, ax = plt.subplots(5, 1, figsize=(11, 13), sharex=True)
    ts, (r, p, y) = col("ATTITUDE", ["roll", "pitch", "yaw"], math.degrees(1.0))
    for v, lab in ((r, "roll"), (p, "pitch"), (y, "yaw")):
        ax[0].plot(ts, v, label=lab, lw=0.9)
    ax[0].set_ylabel("attitude [deg]")
    ts, rates = col("ATTITUDE", ["rollspeed", "pitchspeed", "yawspeed"], math.degrees(1.0))
    for v, lab in zip(rates, ("p", "q", "r"), strict=True):
        ax[1].plot(ts, v, label=lab, lw=0.8)
    ax[1].set_ylabel("rates [deg/s]")
    ts, rc = col("RC_CHANNELS", ["chan1_raw", "chan2_raw", "chan3_raw", "chan4_raw"])
    for v, lab in zip(rc, ("roll", "pitch", "throttle", "yaw"), strict=True):
        ax[2].plot(ts, [x if x != 65535 else float("nan") for x in v], label=lab, lw=0.9)
    ax[2].set_ylabel("RC in [us]")
    ts, esc = col("SERVO_OUTPUT_RAW", ["servo1_raw", "servo2_raw", "servo3_raw", "servo4_raw"])
    for i, v in enumerate(esc):
        ax[3].plot(ts, v, label=f"M{i + 1}", lw=0.8)
    ax[3].set_ylabel("ESC [us]")
    ts, (mv, load) = col("SYS_STATUS", ["voltage_battery", "load"])
    ax[4].plot(ts, [x / 1000.0 if x != 65535 else float("nan") for x in mv], label="battery V",
               color="tab:red")
    ax[4].set_ylabel("battery [V]")
    ax4b = ax[4].twinx()
    ax4b.plot(ts, [x / 10.0 for x in load], label="load %", color="tab:gray", lw=0.8)
    ax4b.set_ylabel("loop load [%]")
    armed = [(t - t0, bool(m.base_mode & 128)) for t, m in s.get("HEARTBEAT", [])]
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
        last = None
        for t, on in armed:
            if on and last is not True:
                a.axvline(t, color="green", ls="--", lw=0.7)
            if not on and last is True:
                a.axvline(t, color="black", ls="--", lw=0.7)
            last = on
    ax[-1].set_xlabel("time [s]")
    fig.suptitle(f"{path.name}  (green: armed, black: disarmed)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    print(f"plot: {out}")
    return 0


def run(args: argparse.Namespace) -> int:
    if not args.tlog.is_file():
        print(f"megafc plot: no such file {args.tlog}", file=sys.stderr)
        return 2
    return plot(args.tlog, args.out)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot a recorded .tlog to PNG", description=__doc__)
    p.add_argument("tlog", type=Path, metavar="FILE.tlog")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png")
    p.set_defaults(func=run)
