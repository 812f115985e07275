"""The connection helper survives a vanished serial port: a pty plays the board's USB serial,
disappears (cable pulled) and comes back under the same path."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

from mav_harness import mavlink2

from megafc.link.connection import Connection, parse_url


class FakeBoard:
    """Heartbeats (and a counter in SYS_STATUS) on a pty whose slave is linked at `path`."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.link = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self.stop = threading.Event()
        self.plug()

    def plug(self) -> None:
        self.master, slave = os.openpty()
        name = os.ttyname(slave)
        os.close(slave)
        tmp = self.path.with_suffix(".new")
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(name)
        os.replace(tmp, self.path)
        self.alive = True
        threading.Thread(target=self._run, args=(self.master,), daemon=True).start()

    def unplug(self) -> None:
        self.alive = False
        self.path.unlink()
        os.close(self.master)

    def _run(self, fd: int) -> None:
        while not self.stop.is_set() and self.alive:
            hb = self.link.heartbeat_encode(mavlink2.MAV_TYPE_QUADROTOR,
                                            mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0, 3)
            try:
                os.write(fd, hb.pack(self.link))
            except OSError:
                return
            time.sleep(0.05)


def test_url_forms():
    assert parse_url("/dev/ttyACM0") == ("/dev/ttyACM0", 115200, True)
    assert parse_url("/dev/ttyUSB1,57600") == ("/dev/ttyUSB1", 57600, True)
    assert parse_url("tcp:127.0.0.1:5760")[2] is False
    assert parse_url("udpin:0.0.0.0:14550")[2] is False


def test_reopens_after_cable_pulled(tmp_path: Path):
    board = FakeBoard(tmp_path / "ttyFAKE")
    said: list[str] = []
    conn = Connection(f"{board.path},115200", log=said.append).open(timeout=5)
    try:
        assert conn.target_system == 1
        board.unplug()
        threading.Timer(1.0, board.plug).start()
        end = time.monotonic() + 10
        while conn.stats.reconnects == 0 and time.monotonic() < end:
            conn.recv(timeout=0.2)
        assert conn.stats.reconnects == 1
        assert any(s.startswith("link lost") for s in said), said
        assert any(s.startswith("link back") and "vehicle heard" in s for s in said), said
        n = conn.stats.received
        end = time.monotonic() + 2
        while conn.stats.received < n + 5 and time.monotonic() < end:
            conn.recv(timeout=0.2)
        assert conn.stats.received >= n + 5  # resumed
    finally:
        board.stop.set()
        conn.close()


def test_udp_silence_is_said_and_the_return_too():
    import socket

    from megafc.link import connection

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    said: list[str] = []
    conn = Connection(f"udpin:127.0.0.1:{port}", log=said.append)
    board = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    link = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    stop = threading.Event()
    paused = threading.Event()

    def beat() -> None:
        while not stop.is_set():
            if not paused.is_set():
                hb = link.heartbeat_encode(mavlink2.MAV_TYPE_QUADROTOR,
                                           mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0, 3)
                board.sendto(hb.pack(link), ("127.0.0.1", port))
            time.sleep(0.05)

    threading.Thread(target=beat, daemon=True).start()
    old = connection.SILENT_S
    connection.SILENT_S = 0.5
    try:
        conn.open(timeout=5)
        paused.set()
        end = time.monotonic() + 3
        while not any("silent" in s for s in said) and time.monotonic() < end:
            conn.recv(timeout=0.1)
        assert any("silent" in s for s in said), said
        assert conn.status.startswith("SILENT")
        paused.clear()
        end = time.monotonic() + 3
        while not any("heard again" in s for s in said) and time.monotonic() < end:
            conn.recv(timeout=0.1)
        assert any("heard again" in s for s in said), said
        assert conn.status == "up"
    finally:
        connection.SILENT_S = old
        stop.set()
        board.close()
        conn.close()
