"""Signing end to end over the SIL server: `megafc signing setup|check|clear`, every tool's
--signing-key, and MAVProxy's `signing` module against a board with a key."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sil_server import megafc, sil_server


@pytest.fixture()
def url():
    with sil_server(speedup=2.0) as u:
        time.sleep(1.5)  # past the start-up calibration
        yield u


def keyfile(tmp_path: Path, text: str) -> Path:
    f = tmp_path / "key.txt"
    f.write_text(text + "\n")
    return f


def test_tools_with_and_without_the_key(url, tmp_path: Path):
    key = keyfile(tmp_path, "hunter2 is not a key")
    r = megafc("signing", "check", "--connect", url, "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["unsigned_commands_accepted"], r.stdout
    r = megafc("signing", "setup", "--connect", url, "--key", str(key))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Signing key set" in r.stdout
    # Unsigned: refused (no answer, the board says why in a STATUSTEXT).
    r = megafc("params", "--connect", url, "set", "ANGLE_MAX", "30")
    assert r.returncode == 1
    r = megafc("arm", "--connect", url)
    assert r.returncode == 1 and "no COMMAND_ACK" in r.stdout
    # Signed with --signing-key: every tool works; reads never needed it.
    r = megafc("params", "--connect", url, "--signing-key", str(key), "set", "ANGLE_MAX", "30")
    assert r.returncode == 0, r.stdout + r.stderr
    r = megafc("params", "--connect", url, "--json", "get", "ANGLE_MAX")
    assert json.loads(r.stdout) == {"ANGLE_MAX": 30.0}
    r = megafc("arm", "--connect", url, "--signing-key", str(key), "--json")
    assert json.loads(r.stdout)["result"] == "ACCEPTED", r.stdout
    r = megafc("disarm", "--connect", url, "--signing-key", str(key))
    assert r.returncode == 0, r.stdout
    r = megafc("signing", "check", "--connect", url, "--signing-key", str(key), "--json")
    out = json.loads(r.stdout)
    assert not out["unsigned_commands_accepted"] and out["signed_commands_accepted"]
    # A wrong key is no key.
    wrong = tmp_path / "wrong.key"
    wrong.write_bytes(bytes(range(32)))  # 32 raw bytes
    r = megafc("params", "--connect", url, "--signing-key", str(wrong), "set", "ANGLE_MAX", "31")
    assert r.returncode == 1
    r = megafc("signing", "clear", "--connect", url)
    assert r.returncode == 2  # needs the current key
    r = megafc("signing", "clear", "--connect", url, "--signing-key", str(key))
    assert r.returncode == 0 and "Signing key cleared" in r.stdout, r.stdout
    r = megafc("params", "--connect", url, "set", "ANGLE_MAX", "32")
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None,
                    reason="MAVProxy not installed (pip install --no-deps MAVProxy)")
def test_mavproxy_signing_module(url, tmp_path: Path):
    """MAVProxy sets the key with `signing setup PASSPHRASE`, then works signed; megafc with the
    same passphrase in a file works too, and MAVProxy's `signing remove` clears it."""
    key = keyfile(tmp_path, "mavproxy-passphrase")
    commands = ["", "signing setup mavproxy-passphrase", "", "param set ANGLE_MAX 27", "",
                "param show ANGLE_MAX", "arm throttle", "", "disarm", ""]
    out = run_mavproxy(url, commands)
    assert "Setup signing key" in out, out
    assert out.count("COMPONENT_ARM_DISARM: ACCEPTED") == 2, out
    r = megafc("params", "--connect", url, "--json", "get", "ANGLE_MAX")
    assert json.loads(r.stdout) == {"ANGLE_MAX": 27.0}
    r = megafc("signing", "check", "--connect", url, "--signing-key", str(key), "--json")
    out2 = json.loads(r.stdout)
    assert not out2["unsigned_commands_accepted"] and out2["signed_commands_accepted"], out2
    out = run_mavproxy(url, ["", "signing key mavproxy-passphrase", "", "signing remove", "", ""])
    assert "Removed signing" in out, out
    r = megafc("signing", "check", "--connect", url, "--json")
    assert json.loads(r.stdout)["unsigned_commands_accepted"]


def run_mavproxy(url: str, commands: list[str]) -> str:
    proc = subprocess.Popen(
        [sys.executable, "-m", "MAVProxy.mavproxy", f"--master={url}", "--no-state",
         "--default-modules=param,arm,cmdlong,signing"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = ""
    try:
        assert proc.stdin is not None
        time.sleep(5)
        for line in commands:
            proc.stdin.write(line + "\n")
            proc.stdin.flush()
            time.sleep(1.5)
        proc.stdin.write("exit\n")
        proc.stdin.flush()
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            out += proc.communicate()[0] or ""
    return out
