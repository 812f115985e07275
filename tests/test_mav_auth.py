"""Who may command (MAV_GCS_SYSID): the ground station commands, every other peer may only read."""

from __future__ import annotations

import math

import pytest
from mav_harness import Gcs, boot, mav

from megafc._fc import ffi, lib

PEER = 77


def pair() -> tuple[Gcs, Gcs]:
    """The ground station (255) and a second peer on the same firmware link."""
    g = Gcs(boot())
    p = Gcs(g.fw, sysid=PEER, rc=False)
    g.run(2.5)
    g.msgs.clear()
    return g, p


def send_from(g: Gcs, p: Gcs, msg) -> None:
    g.send_raw(msg.pack(p.link))


def cmd(p: Gcs, command: int, *params: float):
    q = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
    return p.link.command_long_encode(1, 1, command, 0, *q)


def test_default_is_the_usual_ground_station_sysid():
    g, _ = pair()
    assert g.fw.param("MAV_GCS_SYSID") == 255


@pytest.mark.parametrize(("command", "params"), [
    (mav.MAV_CMD_COMPONENT_ARM_DISARM, (1,)),
    (mav.MAV_CMD_DO_SET_MODE, (1, 1)),
    (mav.MAV_CMD_PREFLIGHT_CALIBRATION, (1,)),
    (mav.MAV_CMD_PREFLIGHT_STORAGE, (2,)),
    (mav.MAV_CMD_SET_MESSAGE_INTERVAL, (30, -1)),
    (mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, (1,)),
])
def test_other_peer_commands_denied(command, params):
    g, p = pair()
    send_from(g, p, cmd(p, command, *params))
    ack = g.wait_type("COMMAND_ACK", command=command)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert ack.target_system == PEER
    g.run(0.1)
    assert f"Refused sysid {PEER}: only MAV_GCS_SYSID 255 commands" in g.texts()
    assert not g.fw.armed and not g.fw.state.calibrating


def test_other_peer_param_set_answered_unchanged():
    g, p = pair()
    send_from(g, p, p.link.param_set_encode(1, 1, b"RATE_RP_P", 0.0,
                                            mav.MAV_PARAM_TYPE_REAL32))
    pv = g.wait_type("PARAM_VALUE", param_id="RATE_RP_P")
    assert pv.param_value == pytest.approx(2.0) and g.fw.param("RATE_RP_P") == 2.0


def test_other_peer_setpoints_mode_and_override_refused_armed():
    g, p = pair()
    assert g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    send_from(g, p, p.link.set_mode_encode(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1))
    q = [math.cos(0.17), math.sin(0.17), 0.0, 0.0]
    for _ in range(10):
        send_from(g, p, p.link.set_attitude_target_encode(0, 1, 1, 0x07, q, 0, 0, 0, 0.9))
        send_from(g, p, p.link.rc_channels_override_encode(1, 1, 2000, 2000, 2000, 2000,
                                                             0, 0, 0, 0))
        g.tick(10)
    assert g.fw.state.mode == lib.FC_MODE_STABILIZE
    assert g.fw.state.offb.accepted == 0
    refusals = [t for t in g.texts() if t.startswith("Refused sysid")]
    assert 1 <= len(refusals) <= 2  # rate-limited: once a second, not per frame


def test_other_peer_may_read():
    g, p = pair()
    send_from(g, p, p.link.param_request_read_encode(1, 1, b"RATE_RP_P", -1))
    assert g.wait_type("PARAM_VALUE", param_id="RATE_RP_P").param_value == pytest.approx(2.0)
    send_from(g, p, cmd(p, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
    assert g.wait_type("COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED
    assert not any(t.startswith("Refused") for t in g.texts())


def test_ground_station_still_commands():
    g, _ = pair()
    assert g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED


def test_zero_lets_anyone_command():
    g, p = pair()
    g.fw.set_param("MAV_GCS_SYSID", 0)
    send_from(g, p, cmd(p, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    assert g.wait_type("COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED
    assert g.fw.armed


def test_gate_function_directly():
    fw = boot()
    fw.set_param("MAV_GCS_SYSID", 200)
    m = ffi.new("mav_auth_msg_t *")
    m.sysid, m.msgid = 5, lib.MAV_AUTH_MSG_HEARTBEAT
    assert lib.mav_auth_allows(m)
    m.msgid, m.command = lib.MAV_AUTH_MSG_COMMAND_LONG, 400  # ARM_DISARM
    assert not lib.mav_auth_allows(m)
    m.command = lib.MAV_AUTH_CMD_REQUEST_MESSAGE
    assert lib.mav_auth_allows(m)
    m.msgid, m.command = 23, 0  # PARAM_SET
    assert not lib.mav_auth_allows(m)
    m.sysid = 200
    assert lib.mav_auth_allows(m)


def test_sil_server_takes_rc_override_only_from_the_ground_station():
    """The SIL server plays the receiver for RC_CHANNELS_OVERRIDE: the same gate applies."""
    from megafc.sil.serve import SimVehicle

    v = SimVehicle()
    gcs = mav.MAVLink(None, srcSystem=255, srcComponent=190)
    peer = mav.MAVLink(None, srcSystem=PEER, srcComponent=190)
    v.feed(peer.rc_channels_override_encode(1, 1, 1900, 1900, 1900, 1900, 0, 0, 0, 0).pack(peer))
    assert not v.overridden
    v.feed(gcs.rc_channels_override_encode(1, 1, 1600, 1500, 1300, 1500, 0, 0, 0, 0).pack(gcs))
    assert v.overridden and v.override[:3] == [1600, 1500, 1300]
