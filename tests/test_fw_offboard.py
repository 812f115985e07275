"""offb_accept's Euler angles and tilt clamp, and offb_euler_to_quat, against the textbook float
formulas in double precision (a reference for any cheaper form: asin and acos are taken through
atan2 there)."""

from __future__ import annotations

import math
import random

import pytest

from megafc._fc import ffi, lib

MASK_ATT_YAW = 0x07


def _quat(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def _accept(q, max_tilt):
    o = ffi.new("offb_t *")
    lib.offb_init(o)
    lib.offb_enter(o, 255, False, 0, 0)
    r = lib.offb_accept(o, ffi.new("float[4]", q), ffi.new("float[3]", [0, 0, 0]), 0.5,
                        MASK_ATT_YAW, True, True, max_tilt, 255, 1000)
    return r, o


@pytest.mark.parametrize("seed", [1, 2])
def test_accept_angles_and_tilt_clamp_match_the_float_formulas(seed):
    rnd = random.Random(seed)
    for _ in range(400):
        roll, pitch, yaw = rnd.uniform(-3.1, 3.1), rnd.uniform(-1.5, 1.5), rnd.uniform(-3.1, 3.1)
        if rnd.random() < 0.5:
            roll, pitch = roll * 0.2, pitch * 0.3
        q = [float(ffi.cast("float", v)) for v in _quat(roll, pitch, yaw)]
        max_tilt = rnd.uniform(0.1, 1.2)
        r, o = _accept(q, max_tilt)
        assert r == lib.OFFB_OK
        w, x, y, z = q
        want_r = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        want_p = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        want_y = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        tilt = math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))
        if tilt > max_tilt:
            want_r, want_p = want_r * max_tilt / tilt, want_p * max_tilt / tilt
            for got, exp in zip(o.q, _quat(want_r, want_p, want_y), strict=True):
                assert got == pytest.approx(exp, abs=2e-5)
        else:
            assert list(o.q) == q
        # near +-90 deg of pitch asin's slope makes float rounding of its argument show
        tol = 2e-5 if abs(want_p) < 1.4 else 5e-4
        assert o.roll == pytest.approx(want_r, abs=tol)
        assert o.pitch == pytest.approx(want_p, abs=tol)
        assert o.yaw == pytest.approx(want_y, abs=2e-5)


def test_euler_to_quat_matches_the_float_formula():
    rnd = random.Random(3)
    q = ffi.new("float[4]")
    for _ in range(500):
        a = [rnd.uniform(-3.2, 3.2), rnd.uniform(-1.6, 1.6), rnd.uniform(-3.2, 3.2)]
        lib.offb_euler_to_quat(*a, q)
        for got, exp in zip(q, _quat(*a), strict=True):
            assert got == pytest.approx(exp, abs=1e-6)
