"""What each parameter row allows while armed: ground-only rows refused, tuning rows only
within in-flight bounds (the table, param_check, and the PARAM_SET refusal text)."""

from __future__ import annotations

import pytest
from mav_harness import Gcs, boot, mav

from megafc._fc import lib
from megafc.sil.native import Firmware

GROUND_ONLY = ("FRAME", "MAV_SYSID", "ESC_IDLE", "ESC_MAX", "ESC_LIMIT", "FS_RX_TIMEOUT",
               "FS_GUARD", "FS_LAND_RATE", "FS_IDLE_TIME", "HOVER_THR", "CRASH_ANGLE",
               "BAT_CRIT", "ACC_TRIM_X", "MAG_OFS_X", "BAT_SCALE", "BAT_LOW", "GYRO_CAL_TIME",
               "IMU_FAIL_RATE", "IMU_BLIND_TIME", "MAV_GCS_SYSID", "OFFB_TIMEOUT",
               "OFFB_RC_LOSS", "RC_DEADBAND")


@pytest.fixture()
def fw() -> Firmware:
    f = Firmware(erase_eeprom=True)
    f.boot(0)
    return f


def idx(name: str) -> int:
    i = lib.param_find(name.encode())
    assert i >= 0, name
    return i


def check(name: str, value: float) -> int:
    return lib.param_check(idx(name), value)


def test_every_row_has_a_rule_and_flight_bounds_inside_the_range():
    for i in range(lib.PARAM_COUNT):
        rule = lib.param_flight_rule(i)
        assert rule in (lib.PARAM_FL_ANY, lib.PARAM_FL_GROUND, lib.PARAM_FL_RANGE)
        if rule == lib.PARAM_FL_RANGE:
            lo, hi = lib.param_flight_min(i), lib.param_flight_max(i)
            assert lib.param_min(i) <= lo < hi <= lib.param_max(i)
            assert lo <= lib.param_default(i) <= hi  # the defaults fly


def test_disarmed_anything_in_range(fw: Firmware):
    lib.param_set_armed_lock(False)
    for name, v in (("RATE_RP_P", 0.0), ("THR_MAX", 1200.0), ("FS_LAND_RATE", 2.0),
                    ("MAV_SYSID", 42.0), ("FRAME", 1.0)):
        assert check(name, v) == lib.PARAM_OK, name


@pytest.mark.parametrize(("name", "value"), [("RATE_RP_P", 0.0), ("THR_MAX", 1200.0),
                                             ("RATE_OUT_MAX", 0.0), ("ANGLE_P", 0.0),
                                             ("RATE_RP_P", 20.0), ("ATT_TAU", 0.1)])
def test_armed_tuning_outside_flight_bounds_refused(fw: Firmware, name, value):
    lib.param_set_armed_lock(True)
    try:
        before = fw.param(name)
        assert lib.param_set(idx(name), value) == lib.PARAM_ERR_FLIGHT_RANGE
        assert fw.param(name) == before
    finally:
        lib.param_set_armed_lock(False)


@pytest.mark.parametrize("name", GROUND_ONLY)
def test_armed_ground_rows_refused(fw: Firmware, name):
    lib.param_set_armed_lock(True)
    try:
        i = idx(name)
        other = lib.param_max(i) if fw.param(name) != lib.param_max(i) else lib.param_min(i)
        assert lib.param_set(i, other) == lib.PARAM_ERR_ARMED
        assert lib.param_set(i, fw.param(name)) == lib.PARAM_OK  # re-sending the value is fine
    finally:
        lib.param_set_armed_lock(False)


def test_armed_tuning_within_bounds_accepted(fw: Firmware):
    lib.param_set_armed_lock(True)
    try:
        for name, v in (("RATE_RP_P", 2.5), ("THR_MAX", 1800.0), ("ANGLE_P", 10.0),
                        ("MAV_RATE_ATT", 20.0)):
            assert lib.param_set(idx(name), v) == lib.PARAM_OK, name
            assert fw.param(name) == v
    finally:
        lib.param_set_armed_lock(False)


def armed_gcs() -> Gcs:
    g = Gcs(boot())
    g.run(2.5)
    assert g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    g.msgs.clear()
    return g


@pytest.mark.parametrize(("name", "value", "text"), [
    ("RATE_RP_P", 0.0, "RATE_RP_P=0 refused: in flight only 0.5..5"),
    ("THR_MAX", 1200.0, "THR_MAX=1200 refused: in flight only 1650..2000"),
    ("FS_LAND_RATE", 2.0, "FS_LAND_RATE=2 refused: only while disarmed"),
    ("FS_IDLE_TIME", 0.0, "FS_IDLE_TIME=0 refused: only while disarmed"),
    ("MAV_SYSID", 42.0, "MAV_SYSID=42 refused: only while disarmed"),
])
def test_param_set_in_flight_refused_with_reason(name, value, text):
    g = armed_gcs()
    before = g.fw.param(name)
    g.param_set(name, value)
    pv = g.wait_type("PARAM_VALUE", param_id=name)
    assert pv.param_value == pytest.approx(before)  # the value in force, unchanged
    g.run(0.1)
    assert text in g.texts()
    assert g.fw.param(name) == before


def test_sysid_unchanged_in_flight_keeps_the_ground_station_heard():
    g = armed_gcs()
    g.param_set("MAV_SYSID", 42.0)
    g.run(0.2)
    ack = g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)  # target sysid 1 still answers
    assert ack.result == mav.MAV_RESULT_ACCEPTED
