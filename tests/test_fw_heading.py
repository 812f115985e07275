"""Firmware heading (flight/heading.c) and the compass in the flight core, through cffi."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mav_harness import Gcs, boot, mav

from megafc._fc import ffi, lib
from megafc.plant.rigid_body import rotation_matrix

FIELD_NED = np.array([240.0, 0.0, 415.7])  # mG: 480 mG, dip 60 deg, north


def _q15(v: float) -> int:
    return max(-32767, min(32767, round(v * 32768)))


def _att(roll: float, pitch: float, yaw: float):
    """An attitude as the last propagation leaves it: angles and their Q15 sin/cos."""
    a = ffi.new("att_t *")
    lib.att_init(a)
    lib.att_set(a, roll, pitch, yaw)
    a.sr_q, a.cr_q = _q15(math.sin(roll)), _q15(math.cos(roll))
    a.sp_q, a.cp_q = _q15(math.sin(pitch)), _q15(math.cos(pitch))
    return a


def _cfg(decl_deg: float = 0.0, tau: float = 2.0):
    c = ffi.new("hdg_config_t *")
    assert lib.hdg_configure(c, 480.0, 0.15, tau, decl_deg, 0.01)
    return c


def _body(roll: float, pitch: float, yaw: float) -> list[float]:
    r = np.array(rotation_matrix(roll, pitch, yaw))
    return [float(x) for x in r.T @ FIELD_NED]


@pytest.mark.parametrize("roll,pitch,yaw", [(0.0, 0.0, 0.7), (0.4, -0.3, -2.5),
                                            (-0.6, 0.5, 3.0), (0.2, 0.9, -0.1)])
def test_tilt_compensated_heading(roll: float, pitch: float, yaw: float):
    h = ffi.new("hdg_t *")
    lib.hdg_reset(h)
    a = _att(roll, pitch, 0.0)
    assert lib.hdg_update(h, a, _body(roll, pitch, yaw), _cfg())
    assert a.yaw == pytest.approx(yaw, abs=1e-4)  # first sample: taken outright


def test_declination_and_complementary_pull():
    h = ffi.new("hdg_t *")
    lib.hdg_reset(h)
    a = _att(0.0, 0.0, 0.0)
    cfg = _cfg(decl_deg=10.0, tau=1.0)
    lib.hdg_update(h, a, _body(0.0, 0.0, 0.0), cfg)
    assert math.degrees(a.yaw) == pytest.approx(10.0, abs=1e-3)
    lib.att_set_yaw(a, 0.0)  # the gyro drifted 10 deg
    for _ in range(100):  # 1 s of 100 Hz samples with tau 1 s: 1 - e^-1 of the error gone
        lib.hdg_update(h, a, _body(0.0, 0.0, 0.0), cfg)
    assert math.degrees(a.yaw) == pytest.approx(10.0 * (1 - math.exp(-1.0)), abs=0.1)


def test_disturbed_field_is_rejected():
    h = ffi.new("hdg_t *")
    lib.hdg_reset(h)
    a = _att(0.0, 0.0, 0.3)
    m = [1.3 * x for x in _body(0.0, 0.0, 2.0)]  # 30 % too strong: a magnet nearby
    assert not lib.hdg_update(h, a, m, _cfg())
    assert a.yaw == pytest.approx(0.3) and h.rejected == 1
    assert not lib.hdg_update(h, a, [math.nan, 0.0, 0.0], _cfg())
    c = ffi.new("hdg_config_t *")
    assert not lib.hdg_configure(c, 0.0, 0.15, 2.0, 0.0, 0.01)  # uncalibrated: not used


def test_arming_cancels_a_calibration_and_start_is_refused_armed():
    g = Gcs(boot())
    g.run(2.5)
    assert g.command(mav.MAV_CMD_DO_START_MAG_CAL, 0, 0, 0).result == mav.MAV_RESULT_ACCEPTED
    assert lib.fc_state().compass.cal_run.state == lib.MAGCAL_COLLECTING
    assert g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    assert lib.fc_state().compass.cal_run.state == lib.MAGCAL_IDLE
    assert g.command(mav.MAV_CMD_DO_START_MAG_CAL, 0, 0, 0).result == mav.MAV_RESULT_DENIED


def test_mpu6050_has_no_compass_to_calibrate():
    g = Gcs(boot(imu="mpu6050"))
    g.run(2.5)
    assert g.command(mav.MAV_CMD_DO_START_MAG_CAL, 0, 0, 0).result == mav.MAV_RESULT_FAILED


def test_integer_compass_scaling_matches_the_float_calibration():
    """compass_sample's integer matrix (axis map, ASA, 1.5 mG per count and the soft/hard-iron
    calibration folded together) against the float formula cal = W (S counts - ofs): within
    0.02 mG plus 1e-4 of the field."""
    import random

    rnd = random.Random(5)
    lib.param_init_defaults()
    names = ("MAG_OFS_X", "MAG_OFS_Y", "MAG_OFS_Z", "MAG_SI_XX", "MAG_SI_YY", "MAG_SI_ZZ",
             "MAG_SI_XY", "MAG_SI_XZ", "MAG_SI_YZ")
    try:
        for _ in range(20):
            vals = ([rnd.uniform(-150, 150) for _ in range(3)]
                    + [rnd.uniform(0.9, 1.1) for _ in range(3)]
                    + [rnd.uniform(-0.05, 0.05) for _ in range(3)])
            for n, v in zip(names, vals, strict=True):
                assert lib.param_set(getattr(lib, "P_" + n), v) == lib.PARAM_OK
            c = ffi.new("compass_t *")
            lib.compass_init(c)
            m = ffi.new("mpu_t *")
            asa = [rnd.uniform(0.95, 1.2) for _ in range(3)]
            for i in range(3):
                m.mag_asa[i] = asa[i]
            ofs, (wxx, wyy, wzz, wxy, wxz, wyz) = vals[:3], vals[3:]
            w = [[wxx, wxy, wxz], [wxy, wyy, wyz], [wxz, wyz, wzz]]
            for _ in range(10):
                counts = [rnd.randint(-600, 600) for _ in range(3)]
                for i in range(3):
                    m.mag[i] = counts[i]
                lib.compass_sample(c, m)
                raw = [counts[1] * asa[1] * 1.5, -counts[0] * asa[0] * 1.5,
                       counts[2] * asa[2] * 1.5]
                d = [raw[i] - ofs[i] for i in range(3)]
                want = [sum(w[i][j] * d[j] for j in range(3)) for i in range(3)]
                size = math.sqrt(sum(x * x for x in want))
                for i in range(3):
                    assert c.cal_q[i] / 8192 == pytest.approx(want[i], abs=0.02 + 1e-4 * size)
                    assert lib.compass_cal_mg(c, i) == pytest.approx(c.cal_q[i] / 8192, abs=1e-3)
    finally:
        lib.param_init_defaults()
