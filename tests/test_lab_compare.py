"""`megafc lab --compare --trajectory helix`: the table on stdout, the plot and the JSON written
(the issue's fresh-clone check, on two controllers to keep it short)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def test_compare_prints_the_table_and_writes_the_plot(tmp_path: Path) -> None:
    plot, table, report = tmp_path / "helix.png", tmp_path / "t.md", tmp_path / "r.json"
    r = subprocess.run([sys.executable, "-m", "megafc", "lab", "--compare", "--trajectory",
                        "helix", "--controllers", "pid,lqg", "--jobs", "2", "--plot", str(plot),
                        "--table", str(table), "--report", str(report)],
                       check=False, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "| controller | position RMS | RMS range | max error | solve p95 |" in out
    rows = [ln for ln in out.splitlines() if ln.startswith(("| pid ", "| lqg "))]
    assert len(rows) == 2
    assert "real time:" in out and "lockstep alone" in out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 10_000
    assert table.read_text().strip() == out.split("\nreal time:")[0].strip()
    doc = json.loads(report.read_text())
    assert [s["controller"] for s in doc["table"]] == ["pid", "lqg"]
    for s in doc["table"]:
        assert 0.0 < s["position_rms_m"]["total"] < 0.03  # both track the helix to cm
        assert s["lab_over_lockstep"] is not None and 0.0 < s["lab_over_lockstep"] < 1.0
