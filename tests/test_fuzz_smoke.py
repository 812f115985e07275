"""CI smoke of the libFuzzer targets (firmware/fuzz): at least 100,000 executions in total, with
every kept regression input replayed first; any crash, sanitizer report or broken invariant
fails. The long runs are `make fuzz SECONDS=N` (README, Fuzzing)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("clang-14") is None,
                                reason="clang-14 absent (make fuzz-deps installs it)")


def test_fuzz_smoke_no_findings():
    subprocess.run(["make", "--no-print-directory", "-s", "-C", str(ROOT), "fuzz-build"],
                   check=True, capture_output=True)
    p = subprocess.run([sys.executable, str(ROOT / "firmware" / "fuzz" / "run.py"), "--smoke",
                        "--json"], capture_output=True, text=True, timeout=900, check=False)
    out = json.loads(p.stdout)
    assert out["findings"] == 0, [r for r in out["targets"] if r["finding"]]
    assert out["executions"] >= 100_000
    assert p.returncode == 0, p.stderr
    assert out["telemetry_coverage"]["edges"] > 0
