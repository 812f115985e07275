"""A lossy relay (drops, flips and delays bytes) between a client and the SIL server: the
parameter download still completes and every SET is verified; the helper counts the damage."""

from __future__ import annotations

import random
import socket
import threading
import time

import pytest
from sil_server import free_port, sil_server

from megafc.link.connection import Connection
from megafc.tools.params import ParamClient, ParamError


class LossyRelay:
    def __init__(self, upstream: tuple[str, int], seed: int, drop: float, flip: float,
                 max_delay: float) -> None:
        self.upstream = upstream
        self.rng = random.Random(seed)
        self.drop, self.flip, self.max_delay = drop, flip, max_delay
        self.port = free_port()
        self.lsock = socket.create_server(("127.0.0.1", self.port))
        self.stop = threading.Event()
        self.damaged = 0
        threading.Thread(target=self._accept, daemon=True).start()

    def _mangle(self, data: bytes) -> bytes:
        out = bytearray()
        for b in data:
            r = self.rng.random()
            if r < self.drop:
                self.damaged += 1
                continue
            if r < self.drop + self.flip:
                b ^= 1 << self.rng.randrange(8)
                self.damaged += 1
            out.append(b)
        return bytes(out)

    def _pipe(self, src: socket.socket, dst: socket.socket) -> None:
        try:
            while not self.stop.is_set():
                data = src.recv(512)
                if not data:
                    break
                time.sleep(self.rng.random() * self.max_delay)  # in order, but late
                dst.sendall(self._mangle(data))
        except OSError:
            pass
        finally:
            for s in (src, dst):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass

    def _accept(self) -> None:
        self.lsock.settimeout(0.5)
        while not self.stop.is_set():
            try:
                client, _ = self.lsock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            up = socket.create_connection(self.upstream)
            threading.Thread(target=self._pipe, args=(client, up), daemon=True).start()
            threading.Thread(target=self._pipe, args=(up, client), daemon=True).start()

    def close(self) -> None:
        self.stop.set()
        self.lsock.close()


@pytest.fixture(scope="module")
def relay():
    with sil_server(speedup=2.0) as url:
        host, port = url.split(":")[1], int(url.split(":")[2])
        r = LossyRelay((host, port), seed=7, drop=0.004, flip=0.004, max_delay=0.01)
        yield f"tcp:127.0.0.1:{r.port}", r
        r.close()


def test_download_and_verified_sets_through_damage(relay):
    url, r = relay
    conn = Connection(url, log=None).open(timeout=15)
    try:
        pc = ParamClient(conn)
        params = pc.fetch_all(timeout=30)
        assert len(params) == pc.count > 40
        values = {"ANGLE_MAX": 28.5, "RATE_RP_P": 1.1, "ESC_IDLE": 1110, "BAT_LOW": 10.2,
                  "FS_GUARD": 1.5, "OFFB_TIMEOUT": 0.7}
        for name, v in values.items():
            for _ in range(3):  # a refusal text lost on the way reads as a refusal: ask again
                try:
                    got = pc.set(name, v)
                    break
                except ParamError:
                    continue
            assert got.value == pytest.approx(v, rel=1e-6)
        for name, v in values.items():
            assert pc.get(name).value == pytest.approx(v, rel=1e-6)
        # the damage was seen and counted
        assert r.damaged > 0
        assert conn.stats.bad_frames + conn.stats.lost > 0
    finally:
        conn.close()
