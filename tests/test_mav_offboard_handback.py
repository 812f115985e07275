"""Offboard hand-back: the pilot always wins, receiver loss runs the receiver failsafe, only the
commanding ground station enters offboard and its HEARTBEAT keeps it there."""

from __future__ import annotations

import pytest
from mav_harness import Gcs, boot, mav
from test_mav_offboard import quat, setpoint

from megafc._fc import ffi, lib

HOVER = (1500, 1500, 1450, 1500, 1000)  # roll, pitch, throttle, yaw, aux


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(2.5)
    return g


def enter(g: Gcs) -> None:
    assert g.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    assert g.rc is not None
    g.rc.set(HOVER)
    g.run(0.1)
    ack = g.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    fly(g, 0.2)
    assert g.fw.state.mode == lib.FC_MODE_OFFBOARD
    g.msgs.clear()


def fly(g: Gcs, seconds: float, heartbeat: bool = False) -> None:
    """Setpoints at 25 Hz (and the GCS heartbeat at 1 Hz when asked)."""
    for i in range(round(seconds / 0.04)):
        setpoint(g, quat(0.05, 0, 0), thrust=0.45)
        if heartbeat and i % 25 == 0:
            g.send(g.link.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0))
        g.tick(10)


@pytest.mark.parametrize(("ch", "width"), [(0, 1600), (1, 1420), (3, 1580)])
def test_stick_beyond_band_returns_to_stabilize(gcs: Gcs, ch, width):
    enter(gcs)
    sticks = list(HOVER)
    sticks[ch] = width
    gcs.rc.set(sticks)
    fly(gcs, 0.1)
    assert gcs.fw.state.mode == lib.FC_MODE_STABILIZE
    assert "Offboard ended: pilot sticks" in gcs.texts()


def test_stick_jitter_inside_band_keeps_offboard(gcs: Gcs):
    enter(gcs)
    gcs.rc.set((1530, 1470, 1450, 1530, 1000))
    fly(gcs, 0.5)
    assert gcs.fw.state.mode == lib.FC_MODE_OFFBOARD


def test_aux_switch_flip_returns_to_stabilize(gcs: Gcs):
    enter(gcs)
    gcs.rc.set((*HOVER[:4], 1900))
    fly(gcs, 0.1)
    assert gcs.fw.state.mode == lib.FC_MODE_STABILIZE
    assert "Offboard ended: pilot aux switch" in gcs.texts()


def test_receiver_loss_in_offboard_runs_the_receiver_failsafe(gcs: Gcs):
    enter(gcs)
    gcs.rc.enabled = False
    fly(gcs, 0.4)
    st = gcs.fw.state
    assert st.mode == lib.FC_MODE_STABILIZE and st.fs.phase != lib.FS_IDLE  # failsafe engaged
    assert "Offboard ended: RC lost, failsafe" in gcs.texts()
    ack = gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1)
    assert ack.result == mav.MAV_RESULT_DENIED  # no way back into offboard mid-failsafe


def test_receiver_loss_kept_while_setpoints_fresh_when_asked(gcs: Gcs):
    gcs.fw.set_param("OFFB_RC_LOSS", 1)
    enter(gcs)
    gcs.rc.enabled = False
    fly(gcs, 1.0)
    assert gcs.fw.state.mode == lib.FC_MODE_OFFBOARD and gcs.fw.state.fs.phase == lib.FS_IDLE
    gcs.run(0.7)  # the stream stops: offboard ends, the receiver failsafe takes over
    assert gcs.fw.state.mode == lib.FC_MODE_STABILIZE and gcs.fw.state.fs.phase != lib.FS_IDLE


def test_setpoints_from_another_peer_refused_when_anyone_may_command(gcs: Gcs):
    gcs.fw.set_param("MAV_GCS_SYSID", 0)
    enter(gcs)
    peer = Gcs(gcs.fw, sysid=77, rc=False)
    for _ in range(5):
        gcs.send_raw(peer.link.set_attitude_target_encode(0, 1, 1, 0x07, quat(0.3, 0, 0), 0, 0,
                                                           0, 0.9).pack(peer.link))
        gcs.tick(10)
    assert gcs.fw.state.offb.roll == pytest.approx(0.05, abs=1e-6)  # the owner's, not 0.3
    assert "Offboard setpoint refused: not the offboard owner" in gcs.texts()
    gcs.send_raw(peer.link.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MODE, 0,
                                               mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1,
                                               0, 0, 0, 0, 0).pack(peer.link))
    assert gcs.wait_type("COMMAND_ACK", command=mav.MAV_CMD_DO_SET_MODE).result == \
        mav.MAV_RESULT_DENIED
    assert gcs.fw.state.offb.owner == 255


def test_losing_the_gcs_heartbeat_leaves_offboard(gcs: Gcs):
    enter(gcs)
    fly(gcs, 2.0, heartbeat=True)
    assert gcs.fw.state.mode == lib.FC_MODE_OFFBOARD and gcs.fw.state.offb.hb_seen
    fly(gcs, 1.8)  # the last heartbeat 1 s into the 2 s above: 2.8 s without one
    assert gcs.fw.state.mode == lib.FC_MODE_OFFBOARD
    fly(gcs, 1.2)
    assert gcs.fw.state.mode == lib.FC_MODE_STABILIZE
    assert "Offboard ended: GCS heartbeat lost" in gcs.texts()


def test_offb_check_order_pilot_first():
    o = ffi.new("offb_t *")
    lib.offb_init(o)
    lib.offb_enter(o, 255, True, 1000, 0)
    w = ffi.new("offb_watch_t *")
    w.armed, w.rc_ok = True, True
    w.roll_us = w.pitch_us = w.yaw_us = 1500
    w.aux_seen, w.aux_us = True, 1000
    w.stick_band_us, w.setpoint_timeout_s, w.gcs_timeout_s = 50.0, 0.5, 3.0
    assert lib.offb_check(o, w, 100_000) == lib.OFFB_STAY
    w.roll_us = 1700
    assert lib.offb_check(o, w, 900_000) == lib.OFFB_EXIT_STICKS  # before the stale stream
    w.roll_us, w.rc_ok = 1500, False
    assert lib.offb_check(o, w, 100_000) == lib.OFFB_EXIT_RC_LOST
    w.keep_on_rc_loss = True
    assert lib.offb_check(o, w, 100_000) == lib.OFFB_STAY
    w.armed = False
    assert lib.offb_check(o, w, 100_000) == lib.OFFB_EXIT_DISARMED
