"""`megafc radio --connect URL [check|calibrate]`: receiver check and endpoint calibration.

check (default): a live bar per channel from RC_CHANNELS (raw pulse widths), with the width the
firmware flies on after its calibration (the RC_* parameters) beside it; Ctrl-C or --duration
ends it, --json prints the minimum, maximum and mean seen per channel.

calibrate: 1. centre roll, pitch and yaw, throttle fully down, hands off (Enter); 2. move every
stick through its whole travel, throttle full up and down (Enter); then it writes
RC_<CH>_MIN/CTR/MAX (roll, pitch, yaw), RC_THR_MIN/MAX and, with --reverse, RC_REV, reads them
back and saves them to the EEPROM. The firmware maps each stick piecewise-linearly so the
measured ends give exactly 1000 and 2000 us and the measured centre exactly 1500 us.
`--timed S` runs each step for S seconds instead of waiting for Enter (scripts, tests).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from rich.console import Console
from rich.live import Live
from rich.table import Table

from megafc.tools.common import add_connect_args
from megafc.tools.gcs import EXIT_OK, EXIT_REFUSED, EXIT_USAGE, Gcs, accepted, mav, open_gcs
from megafc.tools.prompt import enter_pressed, no_terminal

CHANNELS = ("roll", "pitch", "throttle", "yaw", "aux")
STICKS = ("roll", "pitch", "yaw")
REV_BIT = {"roll": 0, "pitch": 1, "throttle": 2, "yaw": 3}
# parameter ranges (firmware/src/config/param_list.h)
RANGES = {"MIN": (900, 1350), "CTR": (1400, 1600), "MAX": (1650, 2200),
          "THR_MIN": (900, 1300), "THR_MAX": (1700, 2200)}
MIN_TRAVEL_US = 300
BAR_WIDTH = 40


def rc_params(gcs: Gcs) -> dict[str, float]:
    names = [f"RC_{s.upper()}_{k}" for s in STICKS for k in ("MIN", "CTR", "MAX")]
    names += ["RC_THR_MIN", "RC_THR_MAX", "RC_REV"]
    out = {}
    for n in names:
        v = gcs.param(n)
        if v is not None:
            out[n] = v
    return out


def mapped(ch: str, raw: int, p: dict[str, float]) -> int:
    """The firmware's stick map (rx/rc_map.c), for the display."""
    if raw in (0, 65535) or ch == "aux" or not p:
        return raw
    if ch == "throttle":
        lo, hi = p["RC_THR_MIN"], p["RC_THR_MAX"]
        out = 1000 + (raw - lo) * 1000 / (hi - lo)
    else:
        key = ch.upper()
        lo, ctr, hi = p[f"RC_{key}_MIN"], p[f"RC_{key}_CTR"], p[f"RC_{key}_MAX"]
        out = 1500 + (raw - ctr) * 500 / ((ctr - lo) if raw < ctr else (hi - ctr))
    out = min(2000, max(1000, round(out)))
    if int(p.get("RC_REV", 0)) & (1 << REV_BIT[ch]):
        out = 3000 - out
    return out


def widths(m: Any) -> list[int]:
    return [m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw, m.chan5_raw]


def bar(v: int) -> str:
    if v in (0, 65535):
        return "[dim]no signal[/]"
    frac = min(1.0, max(0.0, (v - 900) / 1300))  # 900..2200 us: the decoder's valid window
    n = round(frac * BAR_WIDTH)
    return "[green]" + "█" * n + "[/]" + "·" * (BAR_WIDTH - n)


def table(last: list[int], lo: list[int], hi: list[int], p: dict[str, float]) -> Table:
    t = Table(title="receiver (raw 900..2200 us)", expand=False)
    for col in ("channel", "", "raw us", "min", "max", "flown as"):
        t.add_column(col, justify="right" if col not in ("channel", "") else "left")
    for i, ch in enumerate(CHANNELS):
        v = last[i]
        seen = v not in (0, 65535)
        t.add_row(ch, bar(v), str(v) if seen else "-", str(lo[i]) if lo[i] < 9999 else "-",
                  str(hi[i]) if hi[i] else "-", str(mapped(ch, v, p)) if seen else "-")
    return t


class Recorder:
    """RC_CHANNELS samples with min, max and mean per channel."""

    def __init__(self) -> None:
        self.last = [0] * 5
        self.lo = [9999] * 5
        self.hi = [0] * 5
        self.sum = [0.0] * 5
        self.n = [0] * 5

    def add(self, w: list[int]) -> None:
        self.last = w
        for i, v in enumerate(w):
            if v not in (0, 65535):
                self.lo[i] = min(self.lo[i], v)
                self.hi[i] = max(self.hi[i], v)
                self.sum[i] += v
                self.n[i] += 1

    def mean(self, i: int) -> float | None:
        return self.sum[i] / self.n[i] if self.n[i] else None


def _round1(x: float | None) -> float | None:
    return None if x is None else round(x, 1)


def _step(gcs: Gcs, rec: Recorder, p: dict[str, float], seconds: float | None,
          console: Console, live_on: bool) -> None:
    """Records RC_CHANNELS until Enter (or for `seconds`)."""
    end = None if seconds is None else time.monotonic() + seconds
    with Live(table(rec.last, rec.lo, rec.hi, p), console=console, refresh_per_second=10,
              transient=True, auto_refresh=False) as live:
        if not live_on:
            live.stop()
        while end is None or time.monotonic() < end:
            m = gcs.recv(0.05)
            if m is not None and m.get_type() == "RC_CHANNELS":
                rec.add(widths(m))
                if live_on:
                    live.update(table(rec.last, rec.lo, rec.hi, p), refresh=True)
            if end is None and enter_pressed(0):
                break


def check(gcs: Gcs, args: argparse.Namespace, console: Console) -> int:
    p = rc_params(gcs)
    rec = Recorder()
    live_on = not args.json and console.is_terminal
    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        with Live(table(rec.last, rec.lo, rec.hi, p), console=console, refresh_per_second=10,
                  auto_refresh=False) as live:
            if not live_on:
                live.stop()
            while end is None or time.monotonic() < end:
                m = gcs.recv(0.1)
                if m is not None and m.get_type() == "RC_CHANNELS":
                    rec.add(widths(m))
                    if live_on:
                        live.update(table(rec.last, rec.lo, rec.hi, p), refresh=True)
    except KeyboardInterrupt:
        pass
    summary = {ch: {"min": rec.lo[i] if rec.n[i] else None, "max": rec.hi[i] or None,
                    "mean": _round1(rec.mean(i)),
                    "flown_as": mapped(ch, rec.last[i], p) if rec.n[i] else None}
               for i, ch in enumerate(CHANNELS)}
    if args.json:
        print(json.dumps({"command": "radio check", "channels": summary}))
    elif not live_on:
        for ch, s in summary.items():
            print(f"{ch:9s} min {s['min']} max {s['max']} mean {s['mean']}")
    return EXIT_OK if any(rec.n[:4]) else EXIT_REFUSED


def solve(centre: Recorder, sweep: Recorder) -> tuple[dict[str, float], list[str]]:
    """Parameters from the two steps, and the problems that prevent writing them."""
    out: dict[str, float] = {}
    problems: list[str] = []
    for i, ch in enumerate(CHANNELS[:4]):
        if not sweep.n[i] or centre.mean(i) is None:
            problems.append(f"{ch}: no signal")
            continue
        lo, hi = sweep.lo[i], sweep.hi[i]
        if hi - lo < MIN_TRAVEL_US:
            problems.append(f"{ch}: only {hi - lo} us of travel (move the stick end to end)")
            continue
        if ch == "throttle":
            vals = {"RC_THR_MIN": lo, "RC_THR_MAX": hi}
            ranges = {"RC_THR_MIN": RANGES["THR_MIN"], "RC_THR_MAX": RANGES["THR_MAX"]}
        else:
            key = ch.upper()
            ctr = round(centre.mean(i) or 0)
            vals = {f"RC_{key}_MIN": lo, f"RC_{key}_CTR": ctr, f"RC_{key}_MAX": hi}
            ranges = {f"RC_{key}_MIN": RANGES["MIN"], f"RC_{key}_CTR": RANGES["CTR"],
                      f"RC_{key}_MAX": RANGES["MAX"]}
        for name, v in vals.items():
            a, b = ranges[name]
            if not a <= v <= b:
                problems.append(f"{name} = {v} us outside {a}..{b}")
        out.update(vals)
    return out, problems


def calibrate(gcs: Gcs, args: argparse.Namespace, console: Console) -> int:
    word = "radio calibrate"
    if args.timed is None:
        err = no_terminal(word, "needs a terminal to press Enter, or --timed SECONDS")
        if err is not None:
            return err
    rev = None
    if args.reverse is not None:
        names = [s.strip() for s in args.reverse.split(",") if s.strip()]
        bad = [n for n in names if n not in REV_BIT]
        if bad:
            print(f"{word}: unknown channel(s) {', '.join(bad)} (roll, pitch, throttle, yaw)",
                  file=sys.stderr)
            return EXIT_USAGE
        rev = sum(1 << REV_BIT[n] for n in names)
    p = rc_params(gcs)
    live_on = not args.json and console.is_terminal
    say = (lambda s: None) if args.json else console.print
    say("[bold]1/2[/] Centre roll, pitch and yaw, throttle fully DOWN, hands off"
        + (", then press Enter." if args.timed is None else f" ({args.timed:g} s)."))
    centre = Recorder()
    _step(gcs, centre, p, args.timed, console, live_on)
    say("[bold]2/2[/] Move every stick through its whole travel (full circles), throttle full "
        "up and down" + (", then press Enter." if args.timed is None else f" ({args.timed:g} s)."))
    sweep = Recorder()
    _step(gcs, sweep, p, args.timed, console, live_on)
    values, problems = solve(centre, sweep)
    if rev is not None:
        values["RC_REV"] = rev
    if problems:
        if args.json:
            print(json.dumps({"command": word, "result": "REFUSED", "problems": problems,
                              "measured": values}))
        else:
            print(f"{word}: not written: {'; '.join(problems)}", file=sys.stderr)
        return EXIT_REFUSED
    if args.dry_run:
        print(json.dumps({"command": word, "result": "DRY_RUN", "params": values})
              if args.json else f"{word}: would write " +
              " ".join(f"{k}={v:g}" for k, v in values.items()))
        return EXIT_OK
    wrong = []
    for name, v in values.items():
        got = gcs.set_param(name, v)
        if got is None or abs(got - v) > 0.5:
            wrong.append(f"{name}: wrote {v:g}, reads {got}")
    if wrong:
        print(f"{word}: refused by the vehicle: {'; '.join(wrong)}", file=sys.stderr)
        return EXIT_REFUSED
    ack, _ = gcs.command(mav.MAV_CMD_PREFLIGHT_STORAGE, 1)
    saved = accepted(ack)
    if args.json:
        print(json.dumps({"command": word, "result": "DONE" if saved else "NOT_SAVED",
                          "params": values, "saved": saved}))
    else:
        line = " ".join(f"{k}={v:g}" for k, v in values.items())
        print(f"{word}: {line}; " + ("saved to EEPROM" if saved else "NOT saved"))
    return EXIT_OK if saved else EXIT_REFUSED


def run(args: argparse.Namespace) -> int:
    gcs = open_gcs(args)
    if gcs is None:
        return EXIT_USAGE
    console = Console(stderr=True)
    try:
        if args.action == "calibrate":
            return calibrate(gcs, args, console)
        return check(gcs, args, console)
    finally:
        gcs.close()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("radio", help="receiver check (live bars) and endpoint calibration",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", nargs="?", choices=("check", "calibrate"), default="check")
    add_connect_args(p)
    p.add_argument("--duration", type=float, default=None, help="check: stop after S seconds")
    p.add_argument("--timed", type=float, default=None, metavar="S",
                   help="calibrate: each step lasts S seconds instead of waiting for Enter")
    p.add_argument("--reverse", default=None, metavar="CH,...",
                   help="calibrate: reversed channels (roll, pitch, throttle, yaw); "
                        "empty string: none")
    p.add_argument("--dry-run", action="store_true", help="calibrate: show, do not write")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
