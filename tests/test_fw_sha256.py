"""The firmware's SHA-256 (firmware/src/crypto/sha256.c) against FIPS 180-4 / NIST vectors and
hashlib, through the cffi build; and its resumable compression, as the signing verifier uses it."""

from __future__ import annotations

import hashlib
import random

import pytest

from megafc._fc import ffi, lib

# NIST CAVP / FIPS 180-4 example vectors (SHA-256).
NIST = [
    (b"", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"),
    (b"abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"),
    (b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq",
     "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"),
    (b"abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqr"
     b"lmnopqrsmnopqrstnopqrstu",
     "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1"),
]


def fw_sha256(data: bytes, chunk: int = 0) -> bytes:
    s = ffi.new("sha256_t *")
    lib.sha256_init(s)
    step = chunk or max(1, len(data))
    for i in range(0, len(data), step):
        part = data[i:i + step]
        lib.sha256_update(s, part, len(part))
    out = ffi.new("uint8_t[32]")
    lib.sha256_final(s, out)
    return bytes(out)


@pytest.mark.parametrize("msg,digest", NIST)
def test_nist_vectors(msg: bytes, digest: str) -> None:
    assert fw_sha256(msg).hex() == digest
    assert fw_sha256(msg, chunk=7).hex() == digest  # updates that straddle blocks


def test_million_a() -> None:
    data = b"a" * 1_000_000
    assert fw_sha256(data, chunk=1000).hex() == (
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0")


def test_random_lengths_match_hashlib() -> None:
    rng = random.Random(7)
    for n in [*range(0, 130), 255, 256, 1000, 4095]:
        data = bytes(rng.getrandbits(8) for _ in range(n))
        assert fw_sha256(data, chunk=rng.randint(1, 70)) == hashlib.sha256(data).digest(), n


@pytest.mark.parametrize("rounds", [1, 3, 16, 64])
def test_resumable_block_equals_whole(rounds: int) -> None:
    """A block run a few rounds at a time (one call per loop tick) gives the same digest."""
    data = bytes(range(55))  # one padded block
    buf = ffi.new("uint8_t[128]", data)
    assert lib.sha256_pad(buf, len(data), len(data)) == 1
    b = ffi.new("sha256_block_t *")
    lib.sha256_reset(b)
    lib.sha256_block_begin(b, buf)
    calls = 1
    while not lib.sha256_block_rounds(b, rounds):
        calls += 1
    assert calls == -(-64 // rounds)
    assert lib.sha256_block_rounds(b, rounds)  # done stays done, adds nothing twice
    out = ffi.new("uint8_t[32]")
    lib.sha256_digest(b, out, 32)
    assert bytes(out) == hashlib.sha256(data).digest()


def test_padding_two_blocks() -> None:
    data = bytes(range(97))  # a signed 46-byte payload frame: 97 bytes, two blocks
    buf = ffi.new("uint8_t[128]")
    ffi.memmove(buf, data[64:], 33)
    b = ffi.new("sha256_block_t *")
    lib.sha256_reset(b)
    first = ffi.new("uint8_t[64]", data[:64])
    lib.sha256_block_begin(b, first)
    assert lib.sha256_block_rounds(b, 64)
    assert lib.sha256_pad(buf, 33, 97) == 1
    lib.sha256_block_begin(b, buf)
    assert lib.sha256_block_rounds(b, 64)
    out = ffi.new("uint8_t[6]")
    lib.sha256_digest(b, out, 6)
    assert bytes(out) == hashlib.sha256(data).digest()[:6]
