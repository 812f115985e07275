"""A hostile peer on the link, tried again: untrusted floats, rate bounds, request floods, link
statistics, echoed text, parameter types and refusal bursts (native firmware; the float checks
make the AVR image answer the same, see test_avr_mavlink)."""

from __future__ import annotations

import collections
import math

import pytest
from mav_harness import Gcs, boot, mav, stats

from megafc._fc import lib

ATT = mav.MAVLINK_MSG_ID_ATTITUDE
HB = mav.MAVLINK_MSG_ID_HEARTBEAT


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(2.5)
    g.msgs.clear()
    return g


@pytest.mark.parametrize("msgid", [1e10, -1.0, math.nan, math.inf, 0.5, 16777216.0])
def test_set_message_interval_bad_id_denied(gcs: Gcs, msgid: float):
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, 100000)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert lib.mav_stream_interval(lib.MAV_STREAM_HEARTBEAT) == 1_000_000


@pytest.mark.parametrize("cmd", [mav.MAV_CMD_GET_MESSAGE_INTERVAL, mav.MAV_CMD_REQUEST_MESSAGE])
@pytest.mark.parametrize("msgid", [1e10, -5.0, math.nan, 70000.5])
def test_interval_and_request_bad_id_denied(gcs: Gcs, cmd: int, msgid: float):
    assert gcs.command(cmd, msgid).result == mav.MAV_RESULT_DENIED


@pytest.mark.parametrize("mode", [math.nan, 1e10, -1.0, 0.5, 2.0])
def test_do_set_mode_bad_mode_denied(gcs: Gcs, mode: float):
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, mode).result == mav.MAV_RESULT_DENIED
    assert gcs.fw.state.mode == 0


@pytest.mark.parametrize(("us", "expect"), [(1000, 100_000), (60e6, 2_000_000),
                                            (500_000, 500_000), (4e9, 2_000_000)])
def test_heartbeat_stays_between_half_and_ten_hz(gcs: Gcs, us: float, expect: int):
    assert gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, HB, us).result == \
        mav.MAV_RESULT_ACCEPTED
    assert lib.mav_stream_interval(lib.MAV_STREAM_HEARTBEAT) == expect
    assert gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, HB, -1).result == mav.MAV_RESULT_DENIED


def test_tiny_rate_parameter_does_not_stop_attitude(gcs: Gcs):
    gcs.param_set("MAV_RATE_ATT", 1e-5)
    gcs.run(0.5)
    assert gcs.fw.param("MAV_RATE_ATT") == pytest.approx(1e-5)
    assert 0 < lib.mav_stream_interval(lib.MAV_STREAM_ATTITUDE) <= 10_000_000


def test_request_flood_cannot_starve_attitude(gcs: Gcs):
    """PARAM_REQUEST_READ at the full line rate for 10 s: ATTITUDE keeps most of its 50 Hz."""
    gcs.msgs.clear()
    for _ in range(2500):  # 10 s of ticks, a request per tick (more than the line carries)
        gcs.send(gcs.link.param_request_read_encode(1, 1, b"", 3))
        gcs.tick()
    c = collections.Counter(m.get_type() for m in gcs.msgs)
    assert c["ATTITUDE"] >= 0.8 * 50 * 10, c
    assert c["PARAM_VALUE"] > 100  # the flood is still answered, within its budget
    assert c["HEARTBEAT"] >= 9


def send_seq(g: Gcs, msg, skip: int = 0) -> None:
    """Send with the next sequence number (the harness's pack() does not advance it), after
    skipping `skip` numbers, as if that many frames were lost on the way."""
    g.link.seq = (g.link.seq + 1 + skip) % 256
    g.send(msg)


def test_drop_rate_counts_gaps_not_foreign_messages_and_forgets(gcs: Gcs):
    # 200 frames of a message outside the dialect (FTP, as MAVProxy sends): not loss
    for _ in range(200):
        send_seq(gcs, gcs.link.file_transfer_protocol_encode(0, 1, 1, bytes(251)))
        send_seq(gcs, gcs.link.heartbeat_encode(6, 8, 0, 0, 0))
        gcs.tick(2)
    gcs.run(1.2)
    assert gcs.of_type("SYS_STATUS")[-1].drop_rate_comm == 0
    assert stats().rx_unknown >= 200
    # real loss: every other frame missing (a sequence gap of 1 each)
    for _ in range(100):
        send_seq(gcs, gcs.link.heartbeat_encode(6, 8, 0, 0, 0), skip=1)
        gcs.tick(3)
    gcs.run(0.3)
    # 100 lost against ~500 received in the 5 s window (the foreign frames count as received)
    assert 1000 < gcs.of_type("SYS_STATUS")[-1].drop_rate_comm <= 5000
    # ... and it is a window, not a lifetime ratio
    for _ in range(300):
        send_seq(gcs, gcs.link.heartbeat_encode(6, 8, 0, 0, 0))
        gcs.tick(7)
    gcs.run(0.3)
    assert gcs.of_type("SYS_STATUS")[-1].drop_rate_comm == 0


def test_peer_text_is_quoted_as_printable_ascii(gcs: Gcs):
    evil = b"\x1b[2J\x07BAD\x9bNAME\n"
    gcs.send(gcs.link.param_set_encode(1, 1, evil, 1.0, mav.MAV_PARAM_TYPE_REAL32))
    t = gcs.wait_type("STATUSTEXT").text
    assert t == "?[2J?BAD?NAME?: no such parameter", t
    assert all(32 <= ord(ch) < 127 for ch in t)


def test_param_set_with_wrong_type_refused_with_reason(gcs: Gcs):
    gcs.param_set("ESC_IDLE", 1150, ptype=mav.MAV_PARAM_TYPE_REAL32)  # an INT32 parameter
    m = gcs.wait_type("PARAM_VALUE", param_id="ESC_IDLE")
    assert m.param_value == 1100
    t = gcs.wait_type("STATUSTEXT").text
    assert t == "ESC_IDLE=1150 refused: param_type does not match"
    gcs.param_set("ANGLE_MAX", 20.0, ptype=mav.MAV_PARAM_TYPE_UINT8)
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(33.0)


def test_refusal_burst_is_coalesced_not_lost(gcs: Gcs):
    for i in range(30):
        gcs.param_set("ANGLE_MAX", 100.0 + i)
    gcs.run(3.0)
    texts = gcs.texts()
    refused = [t for t in texts if t.startswith("ANGLE_MAX=")]
    more = [int(t.split()[0]) for t in texts if t.endswith(" more refused")]
    assert refused and more
    assert len(refused) + sum(more) == 30, texts


def test_param_index_text(gcs: Gcs):
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"", 32767))
    assert gcs.wait_type("STATUSTEXT").text == "Param #32767: no such parameter"
