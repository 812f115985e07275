"""megafc plot FILE.tlog --out FILE.png: attitude, rates, RC, ESC pulses, battery and load of
a recorded flight (any .tlog: megafc telemetry --log, MAVProxy, Mission Planner).

The time axis is the vehicle's own clock (time_boot_ms of its messages), not the recorder's, so
gaps and bursts of the link do not bend it. Armed spans come from the vehicle's arming events
(its "Armed"/"Disarmed" STATUSTEXT), and from HEARTBEAT changes only when a log has none.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from megafc import args as a

os.environ.setdefault("MAVLINK20", "1")

WANTED = ["ATTITUDE", "RC_CHANNELS", "SERVO_OUTPUT_RAW", "SYS_STATUS", "HEARTBEAT",
          "STATUSTEXT"]
ESC_STYLE = (("tab:red", "-"), ("tab:blue", "--"), ("tab:green", "-."), ("tab:purple", ":"))


def _boot_seconds(m: Any) -> float | None:
    """The vehicle time a message carries, in seconds since boot (None: it carries none)."""
    if hasattr(m, "time_boot_ms"):
        return float(m.time_boot_ms) * 1e-3
    if m.get_type() == "SERVO_OUTPUT_RAW":
        return float(m.time_usec) * 1e-6
    return None


def read_tlog(path: Path) -> dict[str, list[tuple[float, Any]]]:
    """Messages of the autopilot (compid 1) by type, each with its vehicle time [s]. Messages
    without a time field get the recorder's time shifted onto the last vehicle time seen."""
    from pymavlink import mavutil

    series: dict[str, list[tuple[float, Any]]] = defaultdict(list)
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    offset: float | None = None  # vehicle time - recorder time, from the last timed message
    pending: list[tuple[float, Any]] = []  # untimed messages before the first timed one
    while True:
        m = log.recv_match(type=WANTED)
        if m is None:
            break
        if m.get_srcComponent() != 1:
            continue
        wall = float(m._timestamp)
        t = _boot_seconds(m)
        if t is not None:
            offset = t - wall
            if pending:
                for w, pm in pending:
                    series[pm.get_type()].append((w + offset, pm))
                pending.clear()
        elif offset is None:
            pending.append((wall, m))
            continue
        else:
            t = wall + offset
        series[m.get_type()].append((t, m))
    for w, pm in pending:  # no timed message at all: recorder time it is
        series[pm.get_type()].append((w, pm))
    return series


def armed_changes(s: dict[str, list[tuple[float, Any]]]) -> list[tuple[float, bool]]:
    """(time, armed) at each arming event: the vehicle's own texts, else HEARTBEAT changes."""
    from pymavlink import mavutil

    events = []
    for t, m in s.get("STATUSTEXT", []):
        text = str(m.text).strip().lower()
        if text in ("armed", "disarmed"):
            events.append((t, text == "armed"))
    if events:
        return events
    last = None
    for t, m in s.get("HEARTBEAT", []):
        on = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if on != last:
            events.append((t, on))
            last = on
    return events


def _limits(values: list[float], lo_valid: float, hi_valid: float,
            pad: float) -> tuple[float, float] | None:
    """Axis range of the plausible readings only (a 0 V first sample or a 65535 'unknown'
    would flatten the interesting part)."""
    good = [v for v in values if lo_valid <= v <= hi_valid and math.isfinite(v)]
    if not good:
        return None
    lo, hi = min(good), max(good)
    margin = max(pad, 0.05 * (hi - lo))
    return lo - margin, hi + margin


def plot(path: Path, out: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = read_tlog(path)
    if not s.get("ATTITUDE"):
        print(f"megafc plot: no ATTITUDE messages in {path}", file=sys.stderr)
        return 1
    t0 = min(v[0][0] for v in s.values() if v)

    def col(name: str, fields: list[str], scale: float = 1.0
            ) -> tuple[list[float], list[list[float]]]:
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
        ax[2].plot(ts, [x if 0 < x < 65535 else float("nan") for x in v], label=lab, lw=0.9)
    ax[2].set_ylabel("RC in [us]")
    ts, esc = col("SERVO_OUTPUT_RAW", ["servo1_raw", "servo2_raw", "servo3_raw", "servo4_raw"])
    for i, (v, (color, ls)) in enumerate(zip(esc, ESC_STYLE, strict=True)):
        ax[3].plot(ts, v, label=f"M{i + 1}", lw=1.0, color=color, ls=ls)
    lim = _limits([x for v in esc for x in v], 800.0, 2200.0, pad=20.0)
    if lim:
        ax[3].set_ylim(*lim)
    ax[3].set_ylabel("ESC [us]")
    ts, (mv, load) = col("SYS_STATUS", ["voltage_battery", "load"])
    volts = [x / 1000.0 if 0 < x < 65535 else float("nan") for x in mv]
    ax[4].plot(ts, volts, label="battery V", color="tab:red")
    lim = _limits(volts, 1.0, 60.0, pad=0.05)
    if lim:
        ax[4].set_ylim(*lim)
    ax[4].set_ylabel("battery [V]")
    ax4b = ax[4].twinx()
    ax4b.plot(ts, [x / 10.0 for x in load], label="load %", color="tab:gray", lw=0.8)
    ax4b.set_ylabel("loop load [%]")
    changes = armed_changes(s)
    t_end = max(v[-1][0] for v in s.values() if v) - t0
    for axis in ax:
        axis.grid(True, alpha=0.3)
        start: float | None = None
        label: str | None = "armed"
        for t, on in [*changes, (t_end + t0, False)]:
            if on and start is None:
                start = t - t0
            elif not on and start is not None:
                axis.axvspan(start, t - t0, color="tab:green", alpha=0.12, zorder=0,
                             label=label)
                start, label = None, None
    handles, labels = ax4b.get_legend_handles_labels()
    h4, l4 = ax[4].get_legend_handles_labels()
    ax[4].legend(h4 + handles, l4 + labels, loc="upper right", fontsize=8)
    for axis in ax[:4]:
        h, lab = axis.get_legend_handles_labels()
        axis.legend(h, lab, loc="upper right", fontsize=8, ncol=4 if axis is ax[3] else 1)
    ax[-1].set_xlabel("vehicle time [s] (time_boot_ms)")
    fig.suptitle(f"{path.name}  (green band: armed)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    print(f"plot: {out}")
    return 0


def run(args: argparse.Namespace) -> int:
    return plot(args.tlog, args.out)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot a recorded .tlog to PNG", description=__doc__)
    p.add_argument("tlog", type=a.input_file, metavar="FILE.tlog")
    p.add_argument("--out", type=a.output_file, required=True, metavar="FILE.png")
    p.set_defaults(func=run)
