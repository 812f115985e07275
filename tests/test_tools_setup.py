"""The setup tools against the SIL server: calibrate gyro|level|accel, radio, esc-calibrate,
motor-test and reboot, their refusals, and MAVProxy's accelcal / motortest on the same board."""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import pytest
from sil_server import megafc, sil_server

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

OFF = [1000, 1000, 1000, 1000]


@pytest.fixture(scope="module")
def url() -> Iterator[str]:
    with sil_server(speedup=2.0, extra=("--pilot", "accelcal")) as u:
        time.sleep(1.5)  # past the start-up calibration (3 s simulated)
        yield u


class Client:
    """A second ground-station component (sysid 255, the one MAV_GCS_SYSID lets command): reads
    outputs, moves the sticks (RC_CHANNELS_OVERRIDE)."""

    def __init__(self, url: str) -> None:
        self.m = mavutil.mavlink_connection(url, source_system=255, source_component=191,
                                            dialect="ardupilotmega")
        self.m.wait_heartbeat(timeout=10)
        self._stop = threading.Event()
        self._sticks: list[int] | None = None
        self._thread: threading.Thread | None = None

    def outputs(self, timeout: float = 3.0) -> list[int]:
        m = self.m.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=timeout)
        assert m is not None, "no SERVO_OUTPUT_RAW"
        return [m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw]

    def latest_outputs(self) -> list[int]:
        end = time.monotonic() + 0.6
        out = self.outputs()
        while time.monotonic() < end:
            out = self.outputs()
        return out

    def hold_sticks(self, widths: list[int]) -> None:
        """RC_CHANNELS_OVERRIDE at 10 Hz from a thread until release()."""
        self._sticks = widths
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            w = self._sticks
            if w is not None:
                self.m.mav.rc_channels_override_send(1, 1, *w, 0, 0, 0)
            time.sleep(0.1)

    def release(self) -> None:
        self._sticks = None
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2)
        time.sleep(1.2)  # the override lapses after 1 s of simulated time

    def close(self) -> None:
        self._stop.set()
        self.m.close()


@contextlib.contextmanager
def client(url: str) -> Iterator[Client]:
    c = Client(url)
    try:
        yield c
    finally:
        c.close()


# ---- motor test -------------------------------------------------------------------------------
def test_motor_test_runs_then_all_outputs_1000(url):
    r = megafc("motor-test", "2", "10", "1", "--connect", url, "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout)
    assert out["peak_us"] == [1000, 1100, 1000, 1000]
    assert out["final_us"] == OFF and out["stopped"]
    assert "Motor test ended: done, 1000 us" in out["texts"]
    with client(url) as c:
        assert c.latest_outputs() == OFF


def test_motor_test_refusals(url):
    r = megafc("motor-test", "5", "10", "1", "--connect", url)
    assert r.returncode == 2 and "motor must be 1..4" in r.stderr  # user error, nothing sent
    r = megafc("motor-test", "1", "40", "1", "--connect", url)
    assert r.returncode == 1
    assert r.stderr.strip() == ("motor-test: DENIED (Motor test refused: throttle above "
                                "MOT_TEST_MAX)")
    assert megafc("arm", "--connect", url).returncode == 0
    try:
        r = megafc("motor-test", "1", "10", "1", "--connect", url)
        assert r.returncode == 1 and "DENIED (Motor test refused: armed)" in r.stderr
    finally:
        assert megafc("disarm", "--connect", url).returncode == 0
    with client(url) as c:
        c.hold_sticks([1500, 1500, 1300, 1500, 1000])
        time.sleep(0.5)
        r = megafc("motor-test", "1", "10", "1", "--connect", url)
        c.release()
    assert r.returncode == 1
    assert "TEMPORARILY_REJECTED (Motor test refused: throttle not low)" in r.stderr
    assert "Traceback" not in r.stderr


# ---- ESC calibration --------------------------------------------------------------------------
def test_esc_calibrate_high_then_low(url):
    r = megafc("esc-calibrate", "--connect", url, "--props-off", "--high-seconds", "1.5",
               "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout)
    assert out["high_us"] == [2000, 2000, 2000, 2000]
    assert out["final_us"] == OFF and out["text"] == "ESC cal ended: done, 1000 us"


def test_esc_calibrate_needs_confirmation(url):
    r = megafc("esc-calibrate", "--connect", url)  # no terminal, no --props-off
    assert r.returncode == 2 and "--props-off" in r.stderr


def _ignore_sigint() -> None:
    # What a background job of a non-interactive shell (a CI script) inherits.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_esc_calibrate_abort_puts_motors_at_1000(url, sig):
    proc = subprocess.Popen([sys.executable, "-m", "megafc", "esc-calibrate", "--connect", url,
                             "--props-off", "--high-seconds", "20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, MAVLINK20="1"), preexec_fn=_ignore_sigint)
    with client(url) as c:
        # Ctrl-C as soon as the tool reports the board's high pulse (read back from the board's
        # SERVO_OUTPUT_RAW): waiting for this client to see it too could outlast the board's own
        # 30 s high limit at 2x real time, after which the board ends the procedure itself.
        assert proc.stderr is not None
        first = proc.stderr.readline()
        assert "High pulse 2000 us" in first, first + proc.communicate(timeout=20)[1]
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=20)
        assert proc.returncode == 130, first + err
        assert "aborted; outputs [1000, 1000, 1000, 1000]" in err
        assert c.latest_outputs() == OFF


def test_esc_calibrate_killed_tool_link_loss_1000(url):
    """The tool dies without a word: the board stops at the heartbeat timeout."""
    proc = subprocess.Popen([sys.executable, "-m", "megafc", "esc-calibrate", "--connect", url,
                             "--props-off", "--high-seconds", "20"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=dict(os.environ, MAVLINK20="1"))
    with client(url) as c:
        end = time.monotonic() + 20
        while time.monotonic() < end and c.outputs() != [2000] * 4:
            pass
        proc.kill()
        proc.wait(5)
        t0 = time.monotonic()
        while c.outputs() != OFF and time.monotonic() - t0 < 5:
            pass
        # 3 s simulated at 2x real time: about 1.5 s of wall time after the last heartbeat
        assert c.outputs() == OFF and time.monotonic() - t0 < 4


def test_esc_calibrate_refused_with_throttle_up(url):
    with client(url) as c:
        c.hold_sticks([1500, 1500, 1400, 1500, 1000])
        time.sleep(0.5)
        r = megafc("esc-calibrate", "--connect", url, "--props-off", "--high-seconds", "1")
        outs = c.outputs()
        c.release()
    assert r.returncode == 1, r.stdout + r.stderr
    assert "ESC cal refused: throttle not low" in r.stderr
    assert outs == OFF


# ---- gyro, level, reboot ----------------------------------------------------------------------
def test_calibrate_gyro_and_level(url):
    r = megafc("calibrate", "gyro", "--connect", url)
    assert r.returncode == 0 and r.stdout.strip() == "calibrate gyro: Gyro calibrated", r.stderr
    r = megafc("calibrate", "level", "--connect", url, "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["text"] == "Level calibrated"


def test_radio_calibrate_and_check(url):
    """A receiver spanning 1120..1880 (centre 1490 on roll) is measured and written."""
    centre = [1490, 1510, 1100, 1495, 1000]
    proc = subprocess.Popen([sys.executable, "-m", "megafc", "radio", "calibrate", "--connect",
                             url, "--timed", "3", "--reverse", "yaw"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, MAVLINK20="1"))
    with client(url) as c:
        c.hold_sticks(centre)
        assert proc.stderr is not None
        for line in proc.stderr:
            if "2/2" in line:
                break
        for w in ([1120, 1130, 1880, 1120, 0], [1880, 1890, 1100, 1880, 0]) * 4:
            c.hold_sticks(w)
            time.sleep(0.3)
        c.hold_sticks(centre)
        out, err = proc.communicate(timeout=30)
        c.release()
    assert proc.returncode == 0, out + err
    assert "saved to EEPROM" in out
    for name, v in (("RC_ROLL_MIN", 1120), ("RC_ROLL_CTR", 1490), ("RC_ROLL_MAX", 1880),
                    ("RC_PITCH_CTR", 1510), ("RC_THR_MIN", 1100), ("RC_THR_MAX", 1880),
                    ("RC_REV", 8)):
        r = megafc("params", "--connect", url, "--json", "get", name)
        assert json.loads(r.stdout)[name] == v, name
    with client(url) as c:
        c.hold_sticks(centre)
        time.sleep(0.5)
        r = megafc("radio", "--connect", url, "--duration", "1.5", "--json")
        c.release()
    ch = json.loads(r.stdout)["channels"]
    assert ch["roll"]["flown_as"] == 1500 and ch["throttle"]["flown_as"] == 1000
    assert ch["roll"]["mean"] == pytest.approx(1490, abs=1)
    # a stick sweep too short is refused and writes nothing
    r = megafc("radio", "calibrate", "--connect", url, "--timed", "1")
    assert r.returncode == 1 and "only 0 us of travel" in r.stderr
    for name, v in (("RC_ROLL_MIN", 1000), ("RC_ROLL_CTR", 1500), ("RC_ROLL_MAX", 2000),
                    ("RC_PITCH_CTR", 1500), ("RC_THR_MIN", 1000), ("RC_THR_MAX", 2000),
                    ("RC_REV", 0)):
        assert megafc("params", "--connect", url, "set", name, str(v)).returncode == 0


def test_reboot(url):
    assert megafc("arm", "--connect", url).returncode == 0
    r = megafc("reboot", "--connect", url)
    assert r.returncode == 1 and "DENIED (Reboot refused: armed)" in r.stderr
    assert megafc("disarm", "--connect", url).returncode == 0
    r = megafc("reboot", "--connect", url, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["back"] is True
    time.sleep(1.6)  # the gyro calibration after the boot


# ---- accelerometer: megafc, then MAVProxy -----------------------------------------------------
def test_calibrate_accel_six_positions(url):
    r = megafc("calibrate", "accel", "--connect", url, "--auto", "1.2", "--json", timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout)
    assert out["result"] == "DONE" and out["text"].startswith("Accel calibrated, saved")
    p = out["params"]
    # the plant's accelerometer bias (0.015, -0.010, 0.020) g in sensor axes = (0.015, 0.010,
    # -0.020) g in body axes; its scale is exact
    assert p["ACC_OFS_X"] == pytest.approx(0.015, abs=0.004)
    assert p["ACC_OFS_Y"] == pytest.approx(0.010, abs=0.004)
    assert p["ACC_OFS_Z"] == pytest.approx(-0.020, abs=0.004)
    for axis in "XYZ":
        assert p[f"ACC_SCL_{axis}"] == pytest.approx(1.0, abs=0.005)


def test_calibrate_accel_refused_while_armed(url):
    time.sleep(1.0)
    assert megafc("arm", "--connect", url).returncode == 0
    try:
        r = megafc("calibrate", "accel", "--connect", url, "--auto", "1")
    finally:
        megafc("disarm", "--connect", url)
    assert r.returncode == 1 and "Accel cal refused: armed" in r.stderr


def mavproxy(url: str, commands: list[tuple[str, float]], modules: str) -> str:
    proc = subprocess.Popen(
        [sys.executable, "-m", "MAVProxy.mavproxy", f"--master={url}", "--no-state",
         f"--default-modules={modules}"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = ""
    try:
        assert proc.stdin is not None
        time.sleep(6)  # heartbeat, then its parameter fetch
        for line, pause in commands:
            proc.stdin.write(line + "\n")
            proc.stdin.flush()
            time.sleep(pause)
        proc.stdin.write("exit\n")
        proc.stdin.flush()
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            out += proc.communicate()[0] or ""
    return out


needs_mavproxy = pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None,
                                    reason="MAVProxy not installed")


@needs_mavproxy
def test_mavproxy_accelcal_motortest_reboot(url):
    # accelcal: Enter after each "Place vehicle ..." (extra Enters are ignored by MAVProxy)
    steps = [("accelcal", 2.5)] + [("", 2.5)] * 7 + [("motortest 1 0 10 1", 3.0),
                                                     ("reboot", 3.0)]
    out = mavproxy(url, steps, "param,cmdlong,calibration,relay,misc")
    assert "Place vehicle level and press any key." in out, out
    assert "Place vehicle on its BACK and press any key." in out, out
    assert "Accel calibrated, saved" in out, out
    assert "Motor test: motor 1 at 1100 us" in out, out
    assert "Motor test ended: done, 1000 us" in out, out
    assert "Rebooting" in out and "megafc booted" in out, out
