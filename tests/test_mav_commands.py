"""Commands, streams, message intervals and status texts through the native firmware."""

from __future__ import annotations

import collections

import pytest
from mav_harness import Gcs, boot, mav, stats

from megafc._fc import lib


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(2.5)  # past the start-up gyro calibration
    g.msgs.clear()
    return g


def rates(g: Gcs, seconds: float = 4.0) -> dict[str, float]:
    g.msgs.clear()
    g.run(seconds)
    c = collections.Counter(m.get_type() for m in g.msgs)
    return {k: v / seconds for k, v in c.items()}


def test_heartbeat_identity(gcs: Gcs):
    hb = gcs.wait_type("HEARTBEAT", timeout=1.5)
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.type == mav.MAV_TYPE_QUADROTOR
    assert hb.autopilot == mav.MAV_AUTOPILOT_GENERIC
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mav.MAV_STATE_STANDBY
    assert hb.custom_mode == 0
    assert hb.get_msgbuf()[0] == 0xFD  # MAVLink 2


def test_calibrating_status_at_boot():
    g = Gcs(boot())
    hb = g.wait_type("HEARTBEAT", timeout=1.5)
    assert hb.system_status == mav.MAV_STATE_CALIBRATING
    assert "megafc booted" in g.texts()


def test_default_stream_rates(gcs: Gcs):
    r = rates(gcs)
    assert r["HEARTBEAT"] == pytest.approx(1.0, abs=0.3)
    assert r["ATTITUDE"] == pytest.approx(50.0, rel=0.03)
    for name in ("SYS_STATUS", "RAW_IMU", "RC_CHANNELS", "SERVO_OUTPUT_RAW"):
        assert r[name] == pytest.approx(10.0, rel=0.05), name
    # ATTITUDE_TARGET echoes offboard setpoints: not streamed in stabilize unless asked for.
    assert r.get("ATTITUDE_TARGET", 0.0) == 0.0
    assert gcs.fw.state.overruns == 0


def test_arm_disarm_ack_and_heartbeat(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert ack.target_system == 255 and ack.target_component == 190
    hb = gcs.wait_type("HEARTBEAT", timeout=1.5)
    assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert "Armed" in gcs.texts()
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert not gcs.fw.armed


def test_arm_refused_while_calibrating_says_why():
    g = Gcs(boot())
    g.run(0.1)
    ack = g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert ack.result_param2 == lib.ARM_REFUSED_CALIBRATING
    t = g.wait_type("STATUSTEXT")
    assert t.text == "Arm refused: gyro calibrating"


def test_arm_refused_without_imu():
    g = Gcs(boot(imu="none"))
    g.run(2.5)
    ack = g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert any(t.startswith("IMU fault") for t in g.texts())
    assert "Arm refused: IMU not healthy" in [*g.texts(), g.wait_type("STATUSTEXT").text]


def test_unknown_command_unsupported(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_NAV_TAKEOFF)
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED
    ack = gcs.command(mav.MAV_CMD_DO_FENCE_ENABLE)
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED


def test_command_int_gets_ack(gcs: Gcs):
    gcs.send(gcs.link.command_int_encode(1, 1, 0, mav.MAV_CMD_REQUEST_MESSAGE, 0, 0,
                                         mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0))
    ack = gcs.wait_type("COMMAND_ACK")
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.wait_type("AUTOPILOT_VERSION")


def test_command_for_other_system_ignored(gcs: Gcs):
    gcs.send(gcs.link.command_long_encode(9, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0,
                                          0, 0, 0, 0))
    gcs.run(0.3)
    assert not gcs.of_type("COMMAND_ACK")
    assert not gcs.fw.armed


def test_autopilot_version(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    v = gcs.wait_type("AUTOPILOT_VERSION")
    assert v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    assert bytes(v.flight_custom_version[:6]) == b"megafc"
    assert v.flight_sw_version == lib.MAV_FW_VERSION


def test_request_message_one_shot(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_RC_CHANNELS)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_GPS_RAW_INT)
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED


def test_set_message_interval(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_RAW_IMU, 40000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, -1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    r = rates(gcs)
    assert r["RAW_IMU"] == pytest.approx(25.0, rel=0.05)
    assert "ATTITUDE" not in r
    assert lib.mav_stream_interval(lib.MAV_STREAM_RAW_IMU) == 40000
    # 0 restores the default (MAV_RATE_ATT)
    gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 0)
    assert rates(gcs, 2.0)["ATTITUDE"] == pytest.approx(50.0, rel=0.05)
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HEARTBEAT, -1)
    assert ack.result == mav.MAV_RESULT_DENIED
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_GPS_RAW_INT, 1e5)
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED


def test_attitude_target_streams_in_stabilize_when_asked(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE_TARGET, 100000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    r = rates(gcs)
    assert r["ATTITUDE_TARGET"] == pytest.approx(10.0, rel=0.05)
    assert r["ATTITUDE"] == pytest.approx(50.0, rel=0.03)  # one message a tick still keeps rates


def test_get_message_interval(gcs: Gcs):
    gcs.command(mav.MAV_CMD_GET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE)
    gcs.run(0.05)
    (m,) = gcs.of_type("MESSAGE_INTERVAL")
    assert m.message_id == mav.MAVLINK_MSG_ID_ATTITUDE and m.interval_us == 20000


def test_rate_parameters_drive_streams(gcs: Gcs):
    gcs.param_set("MAV_RATE_ATT", 20.0)
    gcs.param_set("MAV_RATE_STR", 2.0)
    r = rates(gcs)
    assert r["ATTITUDE"] == pytest.approx(20.0, rel=0.05)
    assert r["SYS_STATUS"] == pytest.approx(2.0, abs=0.3)


def test_request_data_stream_for_old_clients(gcs: Gcs):
    gcs.send(gcs.link.request_data_stream_encode(1, 1, mav.MAV_DATA_STREAM_ALL, 4, 1))
    gcs.run(0.2)
    r = rates(gcs)
    assert r["ATTITUDE"] == pytest.approx(4.0, abs=0.5)
    assert r["RC_CHANNELS"] == pytest.approx(4.0, abs=0.5)
    assert r["HEARTBEAT"] == pytest.approx(1.0, abs=0.3)
    gcs.send(gcs.link.request_data_stream_encode(1, 1, mav.MAV_DATA_STREAM_RAW_SENSORS, 0, 0))
    gcs.run(0.2)
    assert "RAW_IMU" not in rates(gcs)


def test_mission_request_list_count_zero(gcs: Gcs):
    gcs.send(gcs.link.mission_request_list_encode(1, 1, 0))
    m = gcs.wait_type("MISSION_COUNT")
    assert m.count == 0 and m.target_system == 255


def test_gyro_calibration_command(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    hb = gcs.wait_type("HEARTBEAT", timeout=1.5)
    assert hb.system_status == mav.MAV_STATE_CALIBRATING
    gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and m.text == "Gyro calibrated", 3.0)


def test_level_calibration_command(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 2)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and m.text == "Level calibrated", 3.0)


def test_calibration_refusals(gcs: Gcs):
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 1)  # compass: not here
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED
    gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_CALIBRATION, 1)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert "Calibration refused: armed" in [*gcs.texts(), gcs.wait_type("STATUSTEXT").text]
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_STORAGE, 1)
    assert ack.result == mav.MAV_RESULT_DENIED


def test_sys_status_contents(gcs: Gcs):
    gcs.fw.set_adc(700)
    s = gcs.wait_type("SYS_STATUS", timeout=1.0)
    s = gcs.wait_type("SYS_STATUS", timeout=1.0)
    want = mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    assert s.onboard_control_sensors_present & want == want
    assert s.onboard_control_sensors_health & want == want
    assert s.voltage_battery > 0
    assert s.errors_count1 == 0  # loop overruns


def test_garbage_and_corrupt_frames_counted(gcs: Gcs):
    frame = bytearray(gcs.link.param_request_read_encode(1, 1, b"ANGLE_MAX", -1).pack(gcs.link))
    frame[-1] ^= 0xFF
    gcs.send_raw(bytes(frame) + b"\x00\x55garbage")
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"ANGLE_P", -1))
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_P")
    assert stats().rx_crc_errors == 1
    # a stray start byte swallows the next frame (as on any MAVLink parser): a retry gets through
    gcs.send_raw(b"\xfd\x30")
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"ANGLE_MAX", -1))
    gcs.run(0.1)
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"ANGLE_MAX", -1))
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")


def test_unknown_message_not_an_error(gcs: Gcs):
    gcs.send(gcs.link.system_time_encode(0, 0))
    gcs.send(gcs.link.heartbeat_encode(6, 8, 0, 0, 0))
    gcs.run(0.1)
    s = stats()
    assert s.rx_unknown == 1 and s.rx_crc_errors == 0


def test_raw_imu_is_the_uncalibrated_reading_in_body_axes():
    import struct

    fw = boot()
    fw.set_imu_bytes(struct.pack(">7h", 410, -205, 4055, 340, 655, -131, 66))
    g = Gcs(fw)
    for _ in range(60):
        fw.set_mag_bytes(struct.pack("<3hB", 100, -200, 300, 0x10))
        g.tick(1)
    r = g.wait_type("RAW_IMU", timeout=0.5)
    # sensor FLU -> body FRD: y and z flip; 4096/g -> mG; 65.5/(deg/s) -> mrad/s
    assert (r.xacc, r.yacc, r.zacc) == (100, 50, -990)
    assert (r.xgyro, r.ygyro, r.zgyro) == pytest.approx((175, 35, -18), abs=1)
    # AK8963 -> body: x_b = y_m, y_b = -x_m; 1.5 mGauss per count, ASA 128 (factor 1)
    assert (r.xmag, r.ymag, r.zmag) == (-300, -150, 450)
    assert r.temperature == pytest.approx(2202, abs=2)  # MPU9250: raw/333.87 + 21 degC


def test_arm_refused_without_receiver_says_why():
    g = Gcs(boot(), rc=False)
    g.run(2.5)  # calibration done
    ack = g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result != mav.MAV_RESULT_ACCEPTED
    assert not g.fw.armed
    g.run(0.1)
    assert "Arm refused: no RC signal" in g.texts()
    assert g.fw.esc() == (1000, 1000, 1000, 1000)


def test_sys_status_bits_as_ground_stations_read_them(gcs: Gcs):
    st = gcs.wait_type("SYS_STATUS", timeout=1.5)
    loops = (mav.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
             | mav.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
             | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
    assert st.onboard_control_sensors_present & loops == loops
    assert st.onboard_control_sensors_enabled & loops == loops
    # no fence: never breached (MAVProxy's "fence breach" reads a missing health bit)
    assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
    assert not st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_GEOFENCE
    assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK  # calibrated


def test_prearm_bit_is_unhealthy_while_calibrating():
    g = Gcs(boot())
    st = g.wait_type("SYS_STATUS", timeout=1.5)
    assert st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_PREARM_CHECK
    assert not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK


def test_arming_check_parameter_says_all_checks_on(gcs: Gcs):
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"ARMING_CHECK", -1))
    pv = gcs.wait_type("PARAM_VALUE", param_id="ARMING_CHECK")
    assert pv.param_value == 1.0  # MAVProxy: "all"; no "Arming checks disabled"
    gcs.param_set("ARMING_CHECK", 0.0)
    pv = gcs.wait_type("PARAM_VALUE", param_id="ARMING_CHECK")
    assert pv.param_value == 1.0  # fixed


def test_mode_numbers_decode_to_ardupilot_names(gcs: Gcs):
    from pymavlink import mavutil

    hb = gcs.wait_type("HEARTBEAT", timeout=1.5)
    assert mavutil.mode_string_v10(hb) == "STABILIZE"
    ack = gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1)
    assert ack.result == mav.MAV_RESULT_DENIED  # 1 is ArduCopter's ACRO: not a megafc mode
