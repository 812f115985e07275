"""The README documents every parameter and the two set-up commands."""

from __future__ import annotations

from pathlib import Path

from megafc.sil.native import Firmware

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_every_parameter_documented():
    rows = {line.split("|")[1].strip() for line in README.splitlines()
            if line.startswith("| ") and line.count("|") >= 5}
    missing = [n for n in Firmware().param_names() if n not in rows]
    assert not missing, f"README parameter table lacks {missing}"


def test_setup_commands_shown():
    assert "make sil" in README and "make test" in README
