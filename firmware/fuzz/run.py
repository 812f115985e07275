#!/usr/bin/env python3
"""Runs the libFuzzer targets one after the other (one core) and reports executions, coverage of
firmware/src/telemetry/ (edges, from the mavlink target over its corpus) and findings.

  run.py --seconds N     N seconds in total, split over the targets by WEIGHTS
  run.py --smoke         CI smoke: a fixed number of inputs per target (>= 100,000 in total)
  run.py --json          machine-readable summary

Before fuzzing, every target replays tests/fuzz_regressions/<target>/ (kept crash inputs) and its
corpus in build/fuzz/corpus/<target>/ (the mavlink target also gets fresh seeds from
make_seeds.py). A crash or sanitizer report makes the exit status 1; the input is written to
build/fuzz/crashes/.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
BUILD = Path(os.environ.get("MEGAFC_FUZZ_BUILD", ROOT / "build" / "fuzz"))
REGRESSIONS = ROOT / "tests" / "fuzz_regressions"
TARGETS = ["mavlink", "rx", "eeprom", "lockstep"]
WEIGHTS = {"mavlink": 0.4, "lockstep": 0.3, "eeprom": 0.15, "rx": 0.15}
SMOKE_RUNS = {"mavlink": 20_000, "rx": 50_000, "eeprom": 10_000, "lockstep": 25_000}
FUNC = re.compile(r"^(UN)?COVERED_FUNC: hits: \d+ edges: (\d+)/(\d+) (\S+) (\S+):\d+")


def dirs(target: str) -> list[Path]:
    corpus = BUILD / "corpus" / target
    corpus.mkdir(parents=True, exist_ok=True)
    out = [corpus]
    if target == "mavlink":
        seeds = BUILD / "seeds" / "mavlink"
        subprocess.run([sys.executable, str(HERE / "make_seeds.py"), str(seeds)], check=True,
                       capture_output=True)
        out.append(seeds)
    reg = REGRESSIONS / target
    if reg.is_dir() and any(reg.iterdir()):
        out.append(reg)
    return out


def fuzz(target: str, seconds: float | None, runs: int | None) -> dict[str, object]:
    crashes = BUILD / "crashes"
    crashes.mkdir(parents=True, exist_ok=True)
    args = [str(BUILD / f"fuzz_{target}"), "-print_final_stats=1", "-rss_limit_mb=1024",
            f"-artifact_prefix={crashes}/{target}-", "-timeout=10"]
    if seconds is not None:
        args.append(f"-max_total_time={max(1, int(seconds))}")
    if runs is not None:
        args.append(f"-runs={runs}")
    t0 = time.monotonic()
    p = subprocess.run([*args, *map(str, dirs(target))], capture_output=True, text=True,
                       check=False)
    log = p.stderr
    m = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
    execs = int(m.group(1)) if m else 0
    finding = p.returncode != 0 or "ERROR: " in log or "runtime error" in log
    cov = re.findall(r"cov: (\d+)", log)
    res: dict[str, object] = {"target": target, "executions": execs, "edges": int(cov[-1]) if cov
                              else 0, "seconds": round(time.monotonic() - t0, 1),
                              "finding": finding}
    if finding:
        tail = [ln for ln in log.splitlines() if "ERROR" in ln or "invariant" in ln
                or "runtime error" in ln or "Test unit written" in ln]
        res["report"] = tail[:10] or log.splitlines()[-20:]
    return res


def telemetry_coverage() -> dict[str, object]:
    """Edges of firmware/src/telemetry/ reached by the mavlink corpus."""
    args = [str(BUILD / "fuzz_mavlink"), "-runs=0", "-print_coverage=1",
            *map(str, dirs("mavlink"))]
    p = subprocess.run(args, capture_output=True, text=True, check=False)
    hit = total = 0
    files: dict[str, list[int]] = {}
    for line in p.stderr.splitlines():
        m = FUNC.match(line)
        if m and "/telemetry/" in m.group(5):
            a, b = int(m.group(2)), int(m.group(3))
            hit += a
            total += b
            f = files.setdefault(Path(m.group(5)).name, [0, 0])
            f[0] += a
            f[1] += b
    return {"edges": hit, "of": total, "percent": round(100.0 * hit / total, 1) if total else 0.0,
            "files": {k: f"{v[0]}/{v[1]}" for k, v in sorted(files.items())}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--targets", nargs="*", default=TARGETS, choices=TARGETS)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    results = []
    for t in a.targets:
        if a.smoke:
            r = fuzz(t, None, SMOKE_RUNS[t])
        else:
            share = WEIGHTS[t] / sum(WEIGHTS[x] for x in a.targets)
            r = fuzz(t, a.seconds * share, None)
        results.append(r)
        if not a.json:
            flag = "FINDING" if r["finding"] else "ok"
            print(f"fuzz {t:<9} {r['executions']:>10} executions in {r['seconds']:>7} s, "
                  f"{r['edges']:>5} edges  {flag}", flush=True)
            for ln in r.get("report", []):  # type: ignore[union-attr]
                print(f"    {ln}")
    cov = telemetry_coverage()
    total = sum(int(r["executions"]) for r in results)  # type: ignore[arg-type]
    findings = sum(1 for r in results if r["finding"])
    summary = {"targets": results, "executions": total, "findings": findings,
               "telemetry_coverage": cov}
    if a.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"fuzz total: {total} executions, {findings} targets with findings; telemetry/ "
              f"edges covered {cov['edges']}/{cov['of']} ({cov['percent']} %): {cov['files']}")
    if a.smoke and total < 100_000:
        print("fuzz smoke: fewer than 100,000 executions", file=sys.stderr)
        return 1
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
