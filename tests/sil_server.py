"""Starts `megafc sil --serve` (or `megafc hil --serve`, the AVR image in simavr) on a free local
port for end-to-end tests."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def sil_server(speedup: float = 2.0, extra: tuple[str, ...] = (),
               backend: str = "sil") -> Iterator[str]:
    port = free_port()
    env = dict(os.environ, MAVLINK20="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "megafc", backend, "--serve", f"tcp:127.0.0.1:{port}",
         "--speedup", str(speedup), "--quiet", *extra],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        end = time.monotonic() + 20
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"{backend} server died: {proc.stderr.read().decode()}")
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.2):
                break
            if time.monotonic() > end:
                raise RuntimeError(f"{backend} server did not start")
            time.sleep(0.1)
        yield f"tcp:127.0.0.1:{port}"
    finally:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def megafc(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "megafc", *args], capture_output=True,
                          text=True, timeout=timeout, env=dict(os.environ, MAVLINK20="1"),
                          check=False)
