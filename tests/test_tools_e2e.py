"""The megafc tools, pymavlink's mavlogdump and MAVProxy against the SIL server over TCP."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sil_server import megafc, sil_server

from megafc._fc import lib


def _hil_missing() -> str | None:
    from megafc.hil import harness

    return harness.toolchain_missing()


# The same tools against the native build's server and against the AVR image's (simavr: the
# flashed code's own MAVLink handling, float conversions and timing), paced in real time.
SPEEDUP = {"sil": 2.0, "hil": 1.0}


@pytest.fixture(scope="module", params=list(SPEEDUP))
def server(request):
    if request.param == "hil" and _hil_missing():
        pytest.skip(f"AVR toolchain or simavr missing: {_hil_missing()}")
    speedup = SPEEDUP[request.param]
    with sil_server(speedup=speedup, backend=request.param) as u:
        time.sleep(3.0 / speedup + 0.5)  # past the start-up calibration (2 s simulated)
        yield u, speedup


@pytest.fixture
def url(server):
    return server[0]


def test_params_list_json(url):
    r = megafc("params", "--connect", url, "--json", "list")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["count"] == lib.PARAM_COUNT
    assert out["params"]["ANGLE_MAX"] == pytest.approx(33.0)


def test_params_get_set_refusal(url):
    r = megafc("params", "--connect", url, "set", "ANGLE_MAX", "99")
    assert r.returncode == 1
    assert "ANGLE_MAX=99 refused: out of range 5..60" in r.stderr
    r = megafc("params", "--connect", url, "set", "NO_SUCH_PARAM", "1")
    assert r.returncode == 1 and "no such parameter" in r.stderr
    r = megafc("params", "--connect", url, "set", "ANGLE_MAX", "30")
    assert r.returncode == 0, r.stderr
    assert "read back" in r.stdout and "EEPROM" in r.stdout
    r = megafc("params", "--connect", url, "--json", "get", "ANGLE_MAX")
    assert json.loads(r.stdout) == {"ANGLE_MAX": 30.0}


def test_param_client_decides_by_the_boards_codes(url):
    """PARAM_ERROR, not words: an unknown name is known at the first answer (no table
    download), a refusal carries MAV_PARAM_ERROR; the human reason is the board's text."""
    from pymavlink import mavutil

    from megafc.link.connection import connect
    from megafc.link.params import ParamClient, ParamError

    m = mavutil.mavlink
    with connect(url, log=None) as conn:
        pc = ParamClient(conn)
        with pytest.raises(ParamError) as e:
            pc.get("NO_SUCH_PARAM")
        assert e.value.error == m.MAV_PARAM_ERROR_DOES_NOT_EXIST
        assert pc.params == {}  # decided by the code: the vehicle's table was never fetched
        with pytest.raises(ParamError) as e:
            pc.set("ANGLE_MAX", 99.0)
        assert e.value.error == m.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
        assert "out of range 5..60" in str(e.value)
        with pytest.raises(ParamError) as e:
            pc.set("ARMING_CHECK", 0.0)
        assert e.value.error == m.MAV_PARAM_ERROR_READ_ONLY


def test_params_save_diff_load(url, tmp_path: Path):
    f = tmp_path / "p.parm"
    assert megafc("params", "--connect", url, "save", str(f)).returncode == 0
    assert megafc("params", "--connect", url, "diff", str(f)).returncode == 0
    text = f.read_text().replace("\nANGLE_P ", "\nANGLE_P 6 #").replace("\nRATE_RP_P ",
                                                                      "\nRATE_RP_P 1.25 #")
    f.write_text(text)
    r = megafc("params", "--connect", url, "--json", "diff", str(f))
    assert r.returncode == 3
    assert {d["name"] for d in json.loads(r.stdout)["differences"]} == {"ANGLE_P", "RATE_RP_P"}
    r = megafc("params", "--connect", url, "--json", "load", str(f))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["changed"] == 2
    assert megafc("params", "--connect", url, "diff", str(f)).returncode == 0


def test_params_diff_compares_as_the_board_stores_values(url, tmp_path: Path):
    import numpy as np

    from megafc.tools.params import same_on_board

    board = float(np.float32(0.015001))
    neighbour = float(np.nextafter(np.float32(board), np.float32(1.0)))
    assert board != neighbour and same_on_board(0.015001, 0.015000999)
    assert same_on_board(board, neighbour) and not same_on_board(0.015, 0.0151)
    assert megafc("params", "--connect", url, "set", "RATE_RP_D", "0.015001").returncode == 0
    f = tmp_path / "p.parm"
    assert megafc("params", "--connect", url, "save", str(f)).returncode == 0
    f.write_text(f.read_text().replace("\nRATE_RP_D ", "\nRATE_RP_D 0.015000999 #"))
    r = megafc("params", "--connect", url, "--json", "load", str(f))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["changed"] == 0  # nothing rewritten to EEPROM
    assert megafc("params", "--connect", url, "diff", str(f)).returncode == 0
    assert megafc("params", "--connect", url, "set", "RATE_RP_D", "0.03").returncode == 0


def test_arm_disarm(url):
    r = megafc("arm", "--connect", url, "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads(r.stdout)["result"] == "ACCEPTED"
    r = megafc("disarm", "--connect", url)
    assert r.returncode == 0 and "disarm: ACCEPTED" in r.stdout


def test_arm_refusal_names_the_firmwares_reason(url):
    """The COMMAND_ACK decides (result DENIED, result_param2 = arm_result_t, named from the
    extension's constants); the STATUSTEXT is the reason in words."""
    assert megafc("params", "--connect", url, "set", "BAT_LOW", "26", "--no-save").returncode == 0
    try:
        time.sleep(2.0)  # the low-battery debounce (BAT_TIME)
        r = megafc("arm", "--connect", url, "--json")
        assert r.returncode == 1, r.stdout + r.stderr
        out = json.loads(r.stdout)
        assert (out["result"], out["refusal"], out["refusal_code"]) == (
            "DENIED", "battery", lib.ARM_REFUSED_BATTERY)
        assert any("battery low" in t for t in out["texts"])
    finally:
        megafc("params", "--connect", url, "set", "BAT_LOW", "10.5", "--no-save")
        time.sleep(2.0)


def test_telemetry_log_mavlogdump_and_plot(server, tmp_path: Path):
    url, speedup = server
    tlog = tmp_path / "flight.tlog"
    r = megafc("telemetry", "--connect", url, "--duration", "3", "--log", str(tlog), "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    # 50 Hz simulated ATTITUDE arrives at about 50 Hz per unit of speedup of wall time
    assert s["rates_hz"]["ATTITUDE"] > 30 * speedup
    assert s["link"]["bad_frames"] == 0 and s["link"]["lost"] == 0
    if speedup == SPEEDUP["sil"]:
        assert s["values"]["overruns"] == 0
    else:
        # The AVR image's EEPROM writes block its loop (~3.4 ms a byte, as on the real chip):
        # each `params set` or `load` earlier in this module stores to EEPROM and costs a few
        # overruns (measured: 5 for one set). Streaming itself adds none; the viewer's own
        # stream-rate requests are commands, and handling one can take a tick past its frame
        # on the AVR (seen: 1; README, Known limitations).
        r2 = megafc("telemetry", "--connect", url, "--duration", "1", "--json")
        assert 0 <= json.loads(r2.stdout)["values"]["overruns"] - s["values"]["overruns"] <= 2
    dump = shutil.which("mavlogdump.py") or str(Path(sys.executable).parent / "mavlogdump.py")
    out = subprocess.run([sys.executable, dump, "--types", "ATTITUDE", str(tlog)],
                         capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("ATTITUDE") > 100
    png = tmp_path / "flight.png"
    r = megafc("plot", str(tlog), "--out", str(png))
    assert r.returncode == 0, r.stderr
    assert png.stat().st_size > 10_000


def test_telemetry_asks_for_its_own_stream_rates(url):
    """After a ground station slowed the streams (MAVProxy asks for 4 Hz), the viewer asks for
    the vehicle's defaults again."""
    from pymavlink import mavutil

    # sysid 255: the ground station MAV_GCS_SYSID lets change the streams
    gcs = mavutil.mavlink_connection(url, source_system=255, dialect="ardupilotmega")
    try:
        gcs.wait_heartbeat(timeout=10)
        gcs.mav.request_data_stream_send(1, 1, mavutil.mavlink.MAV_DATA_STREAM_ALL, 4, 1)
        time.sleep(1.0)
        n, end = 0, time.monotonic() + 2.0
        while time.monotonic() < end:
            m = gcs.recv_match(type="ATTITUDE", blocking=True, timeout=0.2)
            n += m is not None
        assert n < 40  # 4 Hz simulated (about 8 Hz of wall time at 2x), not 50
    finally:
        gcs.close()
    r = megafc("telemetry", "--connect", url, "--duration", "3", "--json")
    assert r.returncode == 0, r.stderr
    # the default 50 Hz again (more at the SIL's 2x), not the 4 Hz left behind
    assert json.loads(r.stdout)["rates_hz"]["ATTITUDE"] > 30


def test_no_vehicle_is_a_clear_error():
    r = megafc("params", "--connect", "tcp:127.0.0.1:9", "--timeout", "1", "list")
    assert r.returncode == 2 and "megafc:" in r.stderr


@pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None,
                    reason="MAVProxy not installed (pip install --no-deps MAVProxy)")
def test_mavproxy_as_ground_station(url):
    commands = ["", "param show ANGLE_MAX", "arm throttle", "mode GUIDED_NOGPS", "",
                "mode STABILIZE", "disarm", "", ""]
    proc = subprocess.Popen(
        [sys.executable, "-m", "MAVProxy.mavproxy", f"--master={url}", "--no-state",
         "--default-modules=param,arm,cmdlong,fence,mode"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = ""
    try:
        assert proc.stdin is not None
        time.sleep(6)  # heartbeat, then MAVProxy's own parameter fetch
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
    assert "Detected vehicle 1:1" in out, out
    assert f"Received {lib.PARAM_COUNT} parameters" in out, out
    assert "ANGLE_MAX" in out
    assert out.count("COMPONENT_ARM_DISARM: ACCEPTED") == 2, out
    # ground-station conventions: the health bits and arming checks as MAVProxy reads them
    assert "fence breach" not in out, out
    # MAVProxy's "mode GUIDED_NOGPS" maps to the firmware's offboard mode (it times out after
    # OFFB_TIMEOUT without setpoints, often before the next HEARTBEAT shows the name)
    assert out.count("DO_SET_MODE: ACCEPTED") == 2 and "Mode: offboard" in out, out
    assert "SIM truth on compid 25" in out, out
    assert "Arming checks disabled" not in out, out
