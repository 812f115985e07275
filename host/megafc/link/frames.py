"""Cutting a byte stream into whole MAVLink frames (v1 and v2, signed or not), without decoding.

The SIL server forwards frames between several clients and one serial line: whole frames only,
so that bytes of two senders never interleave inside a frame. Bytes before a start marker are
dropped (a receiver would skip them too). With `check`, only frames of known messages whose CRC
is right are kept: a false start marker in garbage would otherwise claim up to 280 bytes, and a
receiver that resynchronises inside them could swallow the start of the next real frame.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as _dialect
from pymavlink.generator.mavcrc import x25crc

_CRC_EXTRA = {mid: cls.crc_extra for mid, cls in _dialect.mavlink_map.items()}

MAGIC_V1, MAGIC_V2 = 0xFE, 0xFD
_V1_OVERHEAD = 8  # magic len seq sys comp msgid + crc16
_V2_OVERHEAD = 12  # magic len incompat compat seq sys comp msgid[3] + crc16
_V2_SIGNATURE = 13
_SIGNED = 0x01
MAX_FRAME = 2 + _V2_OVERHEAD + 255 + _V2_SIGNATURE


def frame_length(buf: bytes | bytearray, i: int) -> int:
    """Length of the frame starting at buf[i] (a start marker), or 0 if its header is not all
    there yet."""
    magic = buf[i]
    if magic == MAGIC_V2:
        if len(buf) - i < 3:
            return 0
        n = _V2_OVERHEAD + buf[i + 1]
        return n + (_V2_SIGNATURE if buf[i + 2] & _SIGNED else 0)
    if len(buf) - i < 2:
        return 0
    return _V1_OVERHEAD + buf[i + 1]


def msgid(frame: bytes) -> int:
    if frame[0] == MAGIC_V2:
        return frame[7] | frame[8] << 8 | frame[9] << 16
    return frame[5]


def crc_ok(frame: bytes) -> bool:
    """The frame's CRC16 (with its message's CRC extra) is right; unknown messages fail."""
    extra = _CRC_EXTRA.get(msgid(frame))
    if extra is None:
        return False
    end = (_V2_OVERHEAD - 2 + frame[1]) if frame[0] == MAGIC_V2 else (_V1_OVERHEAD - 2 + frame[1])
    crc = x25crc(frame[1:end])
    crc.accumulate(bytes((extra,)))
    return crc.crc == (frame[end] | frame[end + 1] << 8)


class Framer:
    """feed() bytes, get the frames completed by them."""

    def __init__(self, check: bool = False) -> None:
        self._buf = bytearray()
        self._check = check
        self.skipped = 0  # bytes outside any frame
        self.rejected = 0  # frames dropped by the check

    def feed(self, data: bytes) -> list[bytes]:
        buf = self._buf
        buf += data
        out: list[bytes] = []
        i = 0
        n = len(buf)
        while i < n:
            if buf[i] != MAGIC_V2 and buf[i] != MAGIC_V1:
                j1, j2 = buf.find(MAGIC_V1, i), buf.find(MAGIC_V2, i)
                j = min(x for x in (j1, j2, n) if x >= 0)
                self.skipped += j - i
                i = j
                continue
            length = frame_length(buf, i)
            if length == 0 or i + length > n:
                break
            frame = bytes(buf[i:i + length])
            if self._check and not crc_ok(frame):
                self.rejected += 1
                self.skipped += 1
                i += 1  # a false start: look for the next marker inside it
                continue
            out.append(frame)
            i += length
        del buf[:i]
        return out

    @property
    def pending(self) -> int:
        return len(self._buf)
