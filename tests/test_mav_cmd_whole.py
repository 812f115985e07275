"""Command parameters as whole numbers (telemetry/mav_setup.c, mav_setup_cmd_whole): the integer
form the command handlers compare against must say exactly what the float checks it replaced
said (a parameter equal to 0 / 1 / 2, a whole number in [0, max], the motor test's rounding of an
already whole number), for every float the link can carry, NaN and infinities included."""

from __future__ import annotations

import math
import random
import struct

from megafc._fc import ffi, lib

NOT_WHOLE = -(2**31)


def _f32(v: float) -> float:
    return struct.unpack("<f", struct.pack("<f", v))[0]


def _reference(v: float) -> int:
    if math.isfinite(v) and v == math.floor(v) and abs(v) <= 16777215:
        return int(v)
    return NOT_WHOLE


def _values() -> list[float]:
    edge = [0.0, -0.0, 1.0, -1.0, 2.0, 0.5, -0.5, 1.5, 2.0000002, 0.99999994, 30000.0, 30001.0,
            -30000.0, -30001.0, 65535.0, 65536.0, 16777215.0, 16777216.0, -16777215.0,
            -16777216.0, 1e10, -1e10, 3.4e38, 1e-40, math.inf, -math.inf, math.nan, 209.0,
            241.0, 242.0, 246.0, 42429.0]
    rng = random.Random(9)
    rand = [struct.unpack("<f", struct.pack("<I", rng.getrandbits(32)))[0] for _ in range(3000)]
    ints = [float(rng.randint(-20_000_000, 20_000_000)) for _ in range(2000)]
    halves = [rng.randint(-70000, 70000) / 2.0 for _ in range(2000)]
    return [_f32(v) for v in edge + rand + ints + halves]


def test_whole_matches_the_float_checks() -> None:
    values = _values()
    c = ffi.new("mav_cmd_t *")
    for k in range(0, len(values), 7):
        chunk = (values[k:k + 7] + [0.0] * 7)[:7]
        for i, v in enumerate(chunk):
            c.p[i] = v
        lib.mav_setup_cmd_whole(c)
        for i, v in enumerate(chunk):
            w = c.w[i]
            assert w == _reference(v), (v, w)
            # what the float checks said: v == n, and v a whole number in [0, max]
            for n in (0, 1, 2, -1):
                assert (w == n) == (v == n), (v, n)
            for top in (2, 0xFFFF, 0xFFFFFF):
                whole = (not math.isnan(v) and 0.0 <= v <= top and v == math.floor(v))
                assert (0 <= w <= top) == whole, (v, top)
