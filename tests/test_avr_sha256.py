"""The AVR image's SHA-256 in simavr, against hashlib.

On the AVR the compression rounds are assembly (crypto/sha256_avr.S); the native build and
tests/test_fw_sha256.py run the C form. Here the real image verifies MAVLink 2 signed frames: for
each, the verifier's chaining value after its last block must be hashlib's SHA-256 of key + frame
(all 32 bytes, read from the verifier's state), the frame must be verified, and a frame signed
with another key refused. Frames of several payload lengths and contents, a few rounds per tick.
"""

from __future__ import annotations

import hashlib
import os
import struct
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc.hil import harness
from megafc.hil.sign_bench import start_signing

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")

KEY = hashlib.sha256(b"avr sha256 test").digest()
OTHER = hashlib.sha256(b"not the key").digest()
EPOCH_2015 = 1420070400
STATS = ["verified", *[f"refused{i}" for i in range(8)], "blocks", "ts_saves"]
BAD_SIGNATURE = 3


def _stats(h: harness.Hil) -> dict[str, int]:
    addr, size = h.sym("auth_stats")
    return dict(zip(STATS, struct.unpack(f"<{size // 4}I", h.peek(addr, size)), strict=True))


def _chaining_bytes(digest: bytes) -> bytes:
    """How sha256_block_t.h holds a digest in SRAM: eight little-endian words."""
    return b"".join(digest[i:i + 4][::-1] for i in range(0, 32, 4))


@pytest.fixture(scope="module")
def board():
    harness.build()
    h = harness.Hil()
    h.still_mpu6050()
    h.rc(1500, 1500, 1000, 1500)
    h.run_us(6_000_000)  # boot + gyro calibration
    link = mavlink2.MAVLink(None, srcSystem=255, srcComponent=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    start_signing(h, link, KEY, int((time.time() - EPOCH_2015) * 1e5))
    yield h, link
    h.close()


def _frames(link) -> list:
    return [
        link.command_long_encode(1, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                 mavlink2.MAVLINK_MSG_ID_ATTITUDE, 20000 + 1000 * i, 0, 0, 0, 0, 0)
        for i in range(6)
    ] + [
        link.param_set_encode(1, 1, b"SR0_EXTRA1", 4.0, mavlink2.MAV_PARAM_TYPE_REAL32),
        link.command_long_encode(1, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                 mavlink2.MAVLINK_MSG_ID_ATTITUDE, 0xFFFFFFF, 1e9, -3.5, 0, 0,
                                 0),
    ]


def test_chaining_value_matches_hashlib_and_frames_verify(board):
    h, link = board
    auth, size = h.sym("auth")
    before = _stats(h)
    frames = _frames(link)
    for msg in frames:
        data = msg.pack(link)
        h.uart_rx(data)
        h.run_us(100_000)  # verified over several ticks, a chunk of rounds at a time
        h.uart_tx()
        # what the signature covers: key, then the frame up to its 6-byte signature
        digest = hashlib.sha256(KEY + data[:-6]).digest()
        assert _chaining_bytes(digest) in h.peek(auth, size), msg
    after = _stats(h)
    assert after["verified"] - before["verified"] == len(frames)
    assert after[f"refused{BAD_SIGNATURE}"] == before[f"refused{BAD_SIGNATURE}"]
    assert after["blocks"] - before["blocks"] == 2 * len(frames)


def test_frame_signed_with_another_key_is_refused(board):
    h, link = board
    before = _stats(h)
    link.signing.secret_key = OTHER
    try:
        data = link.command_long_encode(1, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                        mavlink2.MAVLINK_MSG_ID_ATTITUDE, 50000, 0, 0, 0, 0,
                                        0).pack(link)
    finally:
        link.signing.secret_key = KEY
    h.uart_rx(data)
    h.run_us(100_000)
    h.uart_tx()
    after = _stats(h)
    assert after[f"refused{BAD_SIGNATURE}"] - before[f"refused{BAD_SIGNATURE}"] == 1
    assert after["verified"] == before["verified"]
