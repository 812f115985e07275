"""The firmware's on-board magnetometer fit (sensors/magcal.c through cffi) against the host fit
on the same samples, and ArduPilot's calibration protocol driven as MAVProxy drives it."""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest
from magcal_data import FIELD, NOISE, errors, samples
from sil_server import sil_server

from megafc._fc import ffi, lib
from megafc.calib import fit as calfit
from megafc.plant.sensors import MagConfig
from megafc.scenario.handheld import true_calibration

os.environ.setdefault("MAVLINK20", "1")


def onboard(m: np.ndarray, c0=(0.0, 0.0, 0.0), min_dist: float = 0.0):
    """Feeds samples until the firmware stops collecting, runs the stepped solve."""
    c = ffi.new("magcal_t *")
    lib.magcal_start(c, list(c0), min_dist)
    taken = []
    for row in m:
        if lib.magcal_add(c, [float(x) for x in row]):
            taken.append(row)
        while c.pend and c.state == lib.MAGCAL_COLLECTING:  # the loop's later ticks
            lib.magcal_step(c)
        if c.state != lib.MAGCAL_COLLECTING:
            break
    steps = 0
    while c.state == lib.MAGCAL_SOLVING:
        lib.magcal_step(c)
        steps += 1
    r = c.res
    w = np.array([[r.w[0], r.w[3], r.w[4]], [r.w[3], r.w[1], r.w[5]], [r.w[4], r.w[5], r.w[2]]])
    return c, np.array(list(r.ofs)), w, np.array(taken), steps


@pytest.mark.parametrize("seed", range(8))
def test_onboard_fit_within_twice_the_host_errors(seed: int):
    m, b, wt = samples(seed, n=3000)
    c, ofs, w, taken, steps = onboard(m)
    assert c.state == lib.MAGCAL_SUCCESS and steps <= 40
    host = calfit.fit(taken)  # the same samples the board took
    assert host.accepted
    e_board = errors(ofs, w, b, wt)
    e_host = errors(host.offset_mG, np.array(host.soft_iron), b, wt)
    # 2x, plus a floor of 0.01 %-points for the case of a host error near zero
    assert e_board[0] <= 2 * e_host[0] + 0.01 and e_board[1] <= 2 * e_host[1] + 0.01
    assert e_board[0] <= 1.0 and e_board[1] <= 2.0
    assert abs(c.res.fitness - NOISE) <= 0.1 * NOISE
    assert abs(c.res.fitness - host.fitness_mG) <= 0.05 * host.fitness_mG
    assert abs(c.res.field - host.field_mG) <= 0.002 * FIELD


def test_onboard_starts_from_old_offsets_or_far_away():
    m, b, wt = samples(21, n=3000)
    for c0 in ((0.0, 0.0, 0.0), tuple(b + 30.0), (900.0, -900.0, 900.0)):
        c, ofs, w, _, _ = onboard(m, c0)
        assert c.state == lib.MAGCAL_SUCCESS, c0
        assert errors(ofs, w, b, wt)[0] <= 1.0


def test_onboard_takes_spread_samples_only():
    m, _, _ = samples(22, n=3000)
    still = np.repeat(m[:1], 500, axis=0)
    c, *_ = onboard(np.vstack([still, m]), min_dist=20.0)
    assert c.offered >= 500 + 300 and c.n <= c.offered - 499
    assert max(c.sector_n) <= lib.MAGCAL_SECTOR_CAP


def test_one_sided_data_never_completes():
    m, _, _ = samples(23, n=3000, zmin=0.3)
    c, *_ = onboard(m)
    assert c.state == lib.MAGCAL_COLLECTING
    assert lib.magcal_completion(c) < 100


def test_field_far_from_earths_is_refused():
    m, b, _ = samples(24, n=3000)
    c, *_ = onboard((m - b) * 2.5 + b)  # ~1,200 mG
    assert c.state == lib.MAGCAL_FAILED and c.fail == lib.MAGCAL_FAIL_RADIUS


def test_sectors_are_the_hosts():
    rng = np.random.default_rng(5)
    u = rng.normal(size=(2000, 3)) * 300
    board = [lib.magcal_sector([float(x) for x in row]) for row in u]
    assert board == list(calfit.sectors(u))


# ---- the protocol against the served SIL vehicle being turned by hand ----------------------
def _link(url: str):
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=255, source_component=190,
                                      dialect="ardupilotmega")
    assert conn.wait_heartbeat(timeout=20) is not None
    return conn


def _command(conn, cmd: int, *p: float):
    p7 = [float(x) for x in p] + [0.0] * (7 - len(p))
    # MAVProxy sends the calibration commands to component 0
    conn.mav.command_long_send(conn.target_system, 0, cmd, 0, *p7)
    end = time.monotonic() + 10
    while time.monotonic() < end:
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=1)
        if m is not None and m.command == cmd:
            return m
    raise AssertionError(f"no COMMAND_ACK for {cmd}")


def _param(conn, name: str) -> float:
    for _ in range(10):
        conn.mav.param_request_read_send(conn.target_system, 1, name.encode(), -1)
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        while m is not None and m.param_id != name:
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if m is not None:
            return float(m.param_value)
    raise AssertionError(f"no PARAM_VALUE {name}")


def _run_to_report(conn, timeout: float = 120.0):
    progress = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv_match(type=["MAG_CAL_PROGRESS", "MAG_CAL_REPORT"], blocking=True, timeout=1)
        if m is None:
            continue
        if m.get_type() == "MAG_CAL_PROGRESS":
            progress.append(m)
        else:
            return progress, m
    raise AssertionError(f"no MAG_CAL_REPORT; last progress {progress[-1:]}")


def _check_against_truth(rep_or_params: dict[str, float]) -> None:
    tc = true_calibration(MagConfig())
    b = np.array(tc["offset_mG"])
    wt = np.array(tc["soft_iron"])
    p = rep_or_params
    ofs = np.array([p["MAG_OFS_X"], p["MAG_OFS_Y"], p["MAG_OFS_Z"]])
    w = np.array([[p["MAG_SI_XX"], p["MAG_SI_XY"], p["MAG_SI_XZ"]],
                  [p["MAG_SI_XY"], p["MAG_SI_YY"], p["MAG_SI_YZ"]],
                  [p["MAG_SI_XZ"], p["MAG_SI_YZ"], p["MAG_SI_ZZ"]]])
    off_pct = 100 * np.linalg.norm(ofs - b) / tc["field_mG"]
    w_pct = 100 * np.linalg.norm(w - wt) / np.linalg.norm(wt)
    assert off_pct <= 1.0 and w_pct <= 2.0, (off_pct, w_pct)
    assert abs(p["MAG_FIELD"] - tc["field_mG"]) <= 0.01 * tc["field_mG"]


NAMES = ("MAG_OFS_X", "MAG_OFS_Y", "MAG_OFS_Z", "MAG_SI_XX", "MAG_SI_YY", "MAG_SI_ZZ",
         "MAG_SI_XY", "MAG_SI_XZ", "MAG_SI_YZ", "MAG_FIELD")


def test_protocol_as_mavproxy_drives_it():
    from pymavlink import mavutil

    mav = mavutil.mavlink
    with sil_server(speedup=10.0, extra=("--scenario", "magcal")) as url:
        conn = _link(url)
        st = conn.recv_match(type="SYS_STATUS", blocking=True, timeout=5)
        assert st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
        assert not st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
        # `magcal start`: mask 0, retry 0, autosave 1
        ack = _command(conn, mav.MAV_CMD_DO_START_MAG_CAL, 0, 0, 1)
        assert ack.result == mav.MAV_RESULT_ACCEPTED
        progress, rep = _run_to_report(conn)
        pct = [p.completion_pct for p in progress]
        assert len(progress) >= 10 and pct == sorted(pct) and pct[0] < 50
        assert progress[-1].cal_status in (mav.MAG_CAL_RUNNING_STEP_ONE,
                                           mav.MAG_CAL_RUNNING_STEP_TWO)
        assert rep.cal_status == mav.MAG_CAL_SUCCESS and rep.autosaved == 1
        assert 0.0 < rep.fitness < 2 * MagConfig().noise_ut * 10
        # MAVProxy accepts after every report
        ack = _command(conn, mav.MAV_CMD_DO_ACCEPT_MAG_CAL, 1)
        assert ack.result == mav.MAV_RESULT_ACCEPTED
        params = {n: _param(conn, n) for n in NAMES}
        assert math.isclose(params["MAG_OFS_X"], rep.ofs_x, rel_tol=1e-6)
        assert math.isclose(params["MAG_SI_XY"], rep.offdiag_x, rel_tol=1e-6)
        _check_against_truth(params)
        end = time.monotonic() + 10
        while time.monotonic() < end:  # the compass is now used for the heading
            st = conn.recv_match(type="SYS_STATUS", blocking=True, timeout=2)
            if st and st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_SENSOR_3D_MAG:
                break
        assert st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
        assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
        conn.close()


def test_protocol_without_autosave_waits_for_accept_and_cancel_stops():
    from pymavlink import mavutil

    mav = mavutil.mavlink
    with sil_server(speedup=10.0, extra=("--scenario", "magcal")) as url:
        conn = _link(url)
        assert _command(conn, mav.MAV_CMD_DO_START_MAG_CAL, 1, 0, 0).result == \
            mav.MAV_RESULT_ACCEPTED
        assert _command(conn, mav.MAV_CMD_DO_CANCEL_MAG_CAL, 0).result == \
            mav.MAV_RESULT_ACCEPTED
        conn.recv_match(type="MAG_CAL_PROGRESS", blocking=True, timeout=1)  # one in flight
        assert conn.recv_match(type="MAG_CAL_PROGRESS", blocking=True, timeout=3) is None
        # a mask naming only a magnetometer the board does not have
        assert _command(conn, mav.MAV_CMD_DO_START_MAG_CAL, 2, 0, 0).result == \
            mav.MAV_RESULT_FAILED
        assert _command(conn, mav.MAV_CMD_DO_START_MAG_CAL, 0, 0, 0).result == \
            mav.MAV_RESULT_ACCEPTED
        _, rep = _run_to_report(conn)
        assert rep.cal_status == mav.MAG_CAL_SUCCESS and rep.autosaved == 0
        assert _param(conn, "MAG_FIELD") == 0.0  # nothing applied before the accept
        assert _command(conn, mav.MAV_CMD_DO_ACCEPT_MAG_CAL, 0).result == \
            mav.MAV_RESULT_ACCEPTED
        params = {n: _param(conn, n) for n in NAMES}
        assert params["MAG_FIELD"] > 0.0
        assert math.isclose(params["MAG_OFS_Y"], rep.ofs_y, rel_tol=1e-6)
        assert math.isclose(params["MAG_SI_ZZ"], rep.diag_z, rel_tol=1e-6)
        _check_against_truth(params)
        conn.close()


@pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None,
                    reason="MAVProxy not installed (pip install --no-deps MAVProxy)")
def test_mavproxy_magcal_start():
    import threading

    with sil_server(speedup=10.0, extra=("--scenario", "magcal")) as url:
        proc = subprocess.Popen(
            [sys.executable, "-m", "MAVProxy.mavproxy", f"--master={url}", "--no-state",
             "--default-modules=param,cmdlong,calibration"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        lines: list[str] = []
        reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")),
                                  daemon=True)
        reader.start()

        def wait_for(text: str, timeout: float) -> bool:
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                if any(text in line for line in list(lines)):
                    return True
                time.sleep(0.5)
            return False

        try:
            assert proc.stdin is not None
            assert wait_for("Detected vehicle", 30), "".join(lines)
            time.sleep(3)  # MAVProxy's own parameter fetch
            proc.stdin.write("magcal start\n")
            proc.stdin.flush()
            # ~75 s of turning at up to 10x real time, then the solve and the report
            assert wait_for("Calibration of compass 0", 180), "".join(lines)
            proc.stdin.write("param show MAG_FIELD\n")
            proc.stdin.flush()
            assert wait_for("MAG_FIELD ", 20), "".join(lines)
            proc.stdin.write("exit\n")
            proc.stdin.flush()
            proc.stdin.close()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        out = "".join(lines)
        assert "Calibration of compass 0 SUCCESS" in out, out
        # MAVProxy's cache follows: the board sent the new values as PARAM_VALUE
        field = re.findall(r"MAG_FIELD\s+([-0-9.]+)", out)
        assert field and float(field[-1]) > 150.0, out
