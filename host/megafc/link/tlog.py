""".tlog files: repeated (8-byte big-endian UNIX time in microseconds, one raw MAVLink frame).

The format MAVProxy and Mission Planner write; pymavlink's `mavlogdump.py` and
`mavutil.mavlink_connection(FILE)` read it back.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import BinaryIO


class TlogWriter:
    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f: BinaryIO | None = self.path.open("wb")
        self.frames = 0

    def write(self, frame: bytes, t: float | None = None) -> None:
        if self._f is None or not frame:
            return
        usec = int((time.time() if t is None else t) * 1e6)
        self._f.write(struct.pack(">Q", usec) + bytes(frame))
        self.frames += 1

    def flush(self) -> None:
        if self._f is not None:
            self._f.flush()

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
