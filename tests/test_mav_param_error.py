"""PARAM_ERROR (common.xml, id 345): refused and unknown parameter requests answered with a code
the ground station can act on, next to the PARAM_VALUE and the STATUSTEXT a human reads."""

from __future__ import annotations

import math

import pytest
from mav_harness import Gcs, boot, mav

from megafc._fc import lib


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(0.1)
    return g


def test_unknown_name_read_and_set(gcs: Gcs) -> None:
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"NO_SUCH", -1))
    e = gcs.wait_type("PARAM_ERROR")
    assert (e.param_id, e.param_index, e.error) == ("NO_SUCH", -1,
                                                     mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)
    assert (e.target_system, e.target_component) == (255, 190)  # addressed to the asker
    gcs.msgs.clear()
    gcs.param_set("NOT_A_PARAM", 1.0, ptype=mav.MAV_PARAM_TYPE_REAL32)
    e = gcs.wait_type("PARAM_ERROR")
    assert (e.param_id, e.error) == ("NOT_A_PARAM", mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)
    assert "no such parameter" in gcs.wait_type("STATUSTEXT").text  # the words stay


def test_unknown_index(gcs: Gcs) -> None:
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"", 999))
    e = gcs.wait_type("PARAM_ERROR")
    assert (e.param_id, e.param_index, e.error) == ("", 999, mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)


@pytest.mark.parametrize(("name", "value"), [("ANGLE_MAX", 99.0), ("ANGLE_MAX", math.nan),
                                             ("ESC_IDLE", 1100.5)])
def test_refused_value(gcs: Gcs, name: str, value: float) -> None:
    gcs.param_set(name, value)
    v = gcs.wait_type("PARAM_VALUE", param_id=name)
    e = gcs.wait_type("PARAM_ERROR", param_id=name)
    assert e.error == mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert e.param_index == v.param_index == lib.param_find(name.encode())


def test_accepted_set_has_no_error(gcs: Gcs) -> None:
    gcs.param_set("ANGLE_MAX", 25.0)
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    gcs.run(0.2)
    assert gcs.of_type("PARAM_ERROR") == []


def test_fixed_row_is_read_only(gcs: Gcs) -> None:
    gcs.param_set("ARMING_CHECK", 0)
    assert gcs.wait_type("PARAM_ERROR").error == mav.MAV_PARAM_ERROR_READ_ONLY


def test_ground_row_while_armed_is_permission_denied(gcs: Gcs) -> None:
    gcs.run(2.5)  # start-up gyro calibration
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    gcs.param_set("ESC_MAX", 1700)
    e = gcs.wait_type("PARAM_ERROR", param_id="ESC_MAX")
    assert e.error == mav.MAV_PARAM_ERROR_PERMISSION_DENIED


def test_set_from_another_station_is_permission_denied(gcs: Gcs) -> None:
    other = Gcs(gcs.fw, sysid=42, compid=190)  # MAV_GCS_SYSID is 255
    other.param_set("ANGLE_MAX", 20.0)
    e = other.wait_type("PARAM_ERROR", param_id="ANGLE_MAX")
    assert (e.error, e.target_system) == (mav.MAV_PARAM_ERROR_PERMISSION_DENIED, 42)
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(33.0)
