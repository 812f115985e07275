"""The SIL server as ground stations and hostile clients meet it: UDP auto-connect, simulator
truth, a flooding client, running out of file descriptors, a restart under megafc telemetry."""

from __future__ import annotations

import contextlib
import json
import os
import random
import resource
import socket
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

import pytest
from pymavlink import mavutil
from sil_server import free_port, sil_server

from megafc.sil.serve import SIM_COMPID

M = mavutil.mavlink


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def recv_until(conn: mavutil.mavfile, pred, timeout: float):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv_match(blocking=True, timeout=0.2)
        if m is not None and pred(m):
            return m
    return None


def test_udp_out_reaches_a_listening_gcs_and_its_replies_reach_the_vehicle():
    """As QGroundControl does: listen on a UDP port, wait for a vehicle, talk back."""
    port = free_udp_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                     dialect="ardupilotmega")
    try:
        with sil_server(speedup=1.0, extra=("--out", f"udp:127.0.0.1:{port}")):
            hb = recv_until(gcs, lambda m: m.get_type() == "HEARTBEAT"
                            and m.get_srcComponent() == 1, 15)
            assert hb is not None and hb.type == M.MAV_TYPE_QUADROTOR
            gcs.mav.param_request_read_send(1, 1, b"ANGLE_MAX", -1)
            pv = recv_until(gcs, lambda m: m.get_type() == "PARAM_VALUE", 5)
            assert pv is not None and pv.param_id == "ANGLE_MAX"
            assert pv.param_value == pytest.approx(33.0)
            # simulator truth from its own component: position, altitude, climb
            truth = {}
            end = time.monotonic() + 5
            while len(truth) < 4 and time.monotonic() < end:
                m = gcs.recv_match(blocking=True, timeout=0.2)
                if m is not None and m.get_srcComponent() == SIM_COMPID:
                    truth[m.get_type()] = m
            assert {"SIMSTATE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT",
                    "VFR_HUD"} <= set(truth)
            assert abs(truth["LOCAL_POSITION_NED"].z) < 0.01  # on the ground
            assert truth["VFR_HUD"].alt == pytest.approx(0.0, abs=0.01)
    finally:
        gcs.close()


def _round_trips(conn: mavutil.mavfile, seconds: float) -> list[float]:
    """PARAM_SET round trips for `seconds`, each with a value of its own (a late answer to an
    earlier set can never be taken for this one); sorted."""
    out: list[float] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end or len(out) < 8:
        out.append(_param_round_trip(conn, 30.0 + 0.01 * (len(out) % 1000)))
    return sorted(out)


def _param_round_trip(conn: mavutil.mavfile, value: float) -> float:
    t0 = time.monotonic()
    conn.mav.param_set_send(1, 1, b"ANGLE_MAX", value, M.MAV_PARAM_TYPE_REAL32)
    m = recv_until(conn, lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "ANGLE_MAX"
                   and abs(m.param_value - value) < 1e-5, 5)
    assert m is not None, "no PARAM_VALUE"
    return time.monotonic() - t0


FLOODER = f"""
import socket, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_sil_serve import _flood_blob
blob = _flood_blob(sys.argv[3])
s = socket.create_connection((sys.argv[1], int(sys.argv[2])))
sent = 0
while sent < 5_000_000:
    sent += s.send(blob)
print(sent)
"""


def _flood_blob(kind: str) -> bytes:
    if kind == "garbage":
        rng = random.Random(1)
        return bytes(rng.getrandbits(8) for _ in range(64 * 1024))
    # valid frames the firmware takes and does not answer: they queue and use the line
    mav = M.MAVLink(None, srcSystem=7, srcComponent=190)
    hb = mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return b"".join(bytes(hb.pack(mav)) for _ in range(3000))


@pytest.mark.parametrize("kind", ["garbage", "heartbeats"])
def test_a_5mb_flood_does_not_delay_another_clients_param_set(kind: str):
    with sil_server(speedup=1.0) as url:
        gcs = mavutil.mavlink_connection(url, source_system=255, dialect="ardupilotmega")
        try:
            assert recv_until(gcs, lambda m: m.get_type() == "HEARTBEAT", 10) is not None
            quiet = _round_trips(gcs, 3.0)
            host, port = url.removeprefix("tcp:").split(":")
            # the flooder is its own process: a thread here would compete with the measuring
            # thread for the interpreter and inflate the very round trips being measured
            flooder = subprocess.Popen([sys.executable, "-c", FLOODER, host, port, kind],
                                       stdout=subprocess.PIPE, text=True)
            time.sleep(0.5)
            loud = _round_trips(gcs, 3.0)
            flooder.terminate()
            flooder.communicate(timeout=10)
            # 3 s of round trips each way, flood against none: the typical and the 90th
            # percentile within 100 ms, none held back a second (the unbounded shared queue
            # delayed them by 15 s per 200 kB). The single worst one is this shared machine's
            # scheduling (quiet runs here reach 100-140 ms too), so it is not the measure.
            def pct(x: list[float], q: float) -> float:
                return x[min(len(x) - 1, int(q * len(x)))]

            for q in (0.5, 0.9):
                assert pct(loud, q) - pct(quiet, q) <= 0.100, (q, quiet, loud)
            assert max(loud) < 1.0, loud
            # and nothing of it outlives the flooder
            time.sleep(0.3)
            assert _param_round_trip(gcs, 33.0) < max(quiet) + 0.1
        finally:
            gcs.close()


def _limit_files(n: int):
    def set_limit() -> None:
        resource.setrlimit(resource.RLIMIT_NOFILE, (n, n))

    return set_limit


def test_out_of_file_descriptors_refuses_connections_and_keeps_serving():
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "megafc", "sil", "--serve", f"tcp:127.0.0.1:{port}",
         "--speedup", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        preexec_fn=_limit_files(64), env=dict(os.environ, MAVLINK20="1"))
    socks: list[socket.socket] = []
    try:
        end = time.monotonic() + 20
        first = None
        while first is None and time.monotonic() < end:
            with contextlib.suppress(OSError):
                first = socket.create_connection(("127.0.0.1", port), 0.2)
            time.sleep(0.1)
        assert first is not None, "server did not start"
        for _ in range(80):  # more than the server can hold
            with contextlib.suppress(OSError):
                socks.append(socket.create_connection(("127.0.0.1", port), 0.5))
        time.sleep(1.0)
        assert proc.poll() is None, proc.stderr.read().decode()
        for s in socks:
            s.close()
        socks.clear()
        time.sleep(0.5)
        gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255,
                                         dialect="ardupilotmega", retries=0)
        try:
            assert recv_until(gcs, lambda m: m.get_type() == "HEARTBEAT", 10) is not None
        finally:
            gcs.close()
        assert proc.poll() is None
    finally:
        for s in socks:
            s.close()
        if first is not None:
            first.close()
        proc.terminate()
        try:
            _, err = proc.communicate(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
    assert b"connection refused" in err, err.decode()[-2000:]


def test_telemetry_reconnects_over_tcp_across_a_server_restart():
    port = free_port()
    url = f"tcp:127.0.0.1:{port}"

    def start() -> subprocess.Popen:
        p = subprocess.Popen([sys.executable, "-m", "megafc", "sil", "--serve", url,
                              "--speedup", "2", "--quiet"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, env=dict(os.environ, MAVLINK20="1"))
        end = time.monotonic() + 20
        while time.monotonic() < end:
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.2):
                return p
            time.sleep(0.1)
        p.kill()
        raise RuntimeError("server did not start")

    server = start()
    tele = subprocess.Popen([sys.executable, "-m", "megafc", "telemetry", "--connect", url,
                             "--duration", "14", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ,
                                                                        MAVLINK20="1"))
    try:
        time.sleep(4)
        server.terminate()
        server.wait(5)
        time.sleep(1.5)
        server = start()
        out, err = tele.communicate(timeout=40)
    finally:
        if tele.poll() is None:
            tele.kill()
        server.terminate()
        server.wait(5)
    assert tele.returncode == 0, err
    assert "Traceback" not in err
    summary = json.loads(out)
    assert summary["link"]["reconnects"] == 1, err
    assert "link lost" in err and "link back" in err, err
    assert summary["rates_hz"]["ATTITUDE"] > 20  # data flowed again after the restart


def test_pilot_scenario_waits_for_the_first_client():
    with sil_server(speedup=4.0, extra=("--pilot", "scenario")) as url:
        time.sleep(3.0)  # 12 s simulated: the hover would be flying by now
        gcs = mavutil.mavlink_connection(url, source_system=255, dialect="ardupilotmega")
        try:
            hb = recv_until(gcs, lambda m: m.get_type() == "HEARTBEAT"
                            and m.get_srcComponent() == 1, 5)
            assert hb is not None and not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
            gcs.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            armed = recv_until(gcs, lambda m: m.get_type() == "HEARTBEAT"
                               and m.get_srcComponent() == 1
                               and m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 10)
            assert armed is not None, "the scenario did not start after the client came"
        finally:
            gcs.close()


def test_telemetry_prints_peer_text_as_printable_ascii():
    from megafc.tools.telemetry import View

    mav = M.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mav.statustext_encode(M.MAV_SEVERITY_INFO, b"NAME\x1b[2J\x07=1 refused")
    msg.pack(mav)
    v = View()
    v.update(mav.decode(msg.get_msgbuf()))
    assert v.all_texts[-1]["text"] == "NAME?[2J?=1 refused"


def test_rc_override_and_manual_control_move_the_simulated_sticks():
    from megafc.sil.serve import SimVehicle

    v = SimVehicle()
    mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
    v.take_override(bytes(mav.rc_channels_override_encode(1, 1, 0, 0, 1500, 65535, 0, 0, 0, 0)
                          .pack(mav)))
    assert v.overridden and v.override[2] == 1500 and v.override[0] == 1500
    v.take_override(bytes(mav.manual_control_encode(1, 400, -1000, 250, 1000, 0).pack(mav)))
    assert v.override[:4] == [1000, 1700, 1250, 2000]  # roll left, pitch forward, yaw right
    for _ in range(300):  # 1.2 s without an override: the sticks go back
        v.step()
    assert not v.overridden
