"""MAVLink 2 signing on the native firmware, with pymavlink as the ground station and as the
attacker: unsigned, wrongly signed, tampered and replayed state-changing frames are all refused;
read-only requests still pass; the key survives a reboot, clears by signed command or by the stick
gesture, and is refused while armed."""

from __future__ import annotations

import hashlib
import time

import pytest
from mav_harness import Gcs, boot, mav, stats

from megafc._fc import lib
from megafc.sil.native import Firmware

KEY = hashlib.sha256(b"correct horse battery staple").digest()
OTHER = hashlib.sha256(b"wrong key").digest()
EPOCH_2015 = 1420070400


def now_ts() -> int:
    return int((time.time() - EPOCH_2015) * 1e5)


def sign(g: Gcs, key: bytes | None, ts: int | None = None, link_id: int = 0) -> None:
    """Sign what g sends from now on with key (None: unsigned)."""
    s = g.link.signing
    if key is None:
        s.secret_key = None
        s.sign_outgoing = False
        return
    s.secret_key = key
    s.sign_outgoing = True
    s.link_id = link_id
    s.timestamp = ts if ts is not None else max(now_ts(), s.timestamp)
    # the firmware's telemetry is unsigned (README, Security): accept it
    s.allow_unsigned_callback = lambda _mav, _msgid: True


def setup_key(g: Gcs, key: bytes = KEY) -> None:
    g.send(g.link.setup_signing_encode(1, 1, list(key), now_ts()))
    g.wait(lambda m: m.get_type() == "STATUSTEXT" and "Signing key set" in m.text)
    assert lib.mav_auth_key_set()
    sign(g, key)


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(2.5)  # past the start-up gyro calibration
    setup_key(g)
    g.msgs.clear()
    return g


def refused() -> list[int]:
    return list(lib.mav_auth_stats().refused)


# Every state-changing message the firmware handles, with one that would visibly act.
def attacks(g: Gcs) -> list[tuple[str, object]]:
    L = g.link
    return [
        ("PARAM_SET", L.param_set_encode(1, 1, b"ANGLE_MAX", 21.0, mav.MAV_PARAM_TYPE_REAL32)),
        ("COMMAND_LONG arm", L.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                   1, 0, 0, 0, 0, 0, 0)),
        ("COMMAND_INT interval", L.command_int_encode(1, 1, 0, mav.MAV_CMD_SET_MESSAGE_INTERVAL,
                                                      0, 0, 0, 1e6, 0, 0, 0, 0, 0)),
        ("COMMAND_LONG storage reset", L.command_long_encode(
            1, 1, mav.MAV_CMD_PREFLIGHT_STORAGE, 0, 2, 0, 0, 0, 0, 0, 0)),
        ("SET_MODE", L.set_mode_encode(1, 1, 1)),
        ("SET_ATTITUDE_TARGET", L.set_attitude_target_encode(0, 1, 1, 0, [1, 0, 0, 0],
                                                             0, 0, 0, 0.6)),
        ("RC_CHANNELS_OVERRIDE", L.rc_channels_override_encode(1, 1, *([1900] * 8))),
        ("REQUEST_DATA_STREAM", L.request_data_stream_encode(1, 1, 0, 1, 1)),
        ("SETUP_SIGNING", L.setup_signing_encode(1, 1, [7] * 32, now_ts())),
        ("SETUP_SIGNING clear", L.setup_signing_encode(1, 1, [0] * 32, 0)),
    ]


def unchanged(g: Gcs, att_rate: float) -> None:
    assert g.fw.param("ANGLE_MAX") == pytest.approx(33.0)
    assert not g.fw.state.arm.state == lib.ARM_ARMED
    assert g.fw.state.mode == 0
    assert lib.mav_auth_key_set()
    assert lib.mav_stream_interval(lib.MAV_STREAM_ATTITUDE) == round(1e6 / att_rate)
    assert not g.of_type("COMMAND_ACK")


@pytest.mark.parametrize("how", ["unsigned", "wrong key", "tampered", "replayed", "stale"])
def test_every_state_changing_message_refused(gcs: Gcs, how: str) -> None:
    frames = []
    for _name, msg in attacks(gcs):
        if how == "unsigned":
            sign(gcs, None)
            frames.append(msg.pack(gcs.link))
        elif how == "wrong key":
            sign(gcs, OTHER)
            frames.append(msg.pack(gcs.link))
        elif how == "stale":
            sign(gcs, KEY, ts=now_ts() - 10 * 60 * 100_000)  # 10 minutes old, new link id
            gcs.link.signing.link_id = 9
            frames.append(msg.pack(gcs.link))
        elif how == "tampered":
            sign(gcs, KEY)
            raw = bytearray(msg.pack(gcs.link))
            raw[10] ^= 0x01  # first payload byte
            crc = mav.x25crc(bytes(raw[1:10 + raw[1]]))
            crc.accumulate(bytes([msg.crc_extra]))
            raw[10 + raw[1]:12 + raw[1]] = crc.crc.to_bytes(2, "little")
            frames.append(bytes(raw))
        else:  # replayed: the attacker recorded frames the ground station sent earlier
            sign(gcs, KEY)
            frames.append(msg.pack(gcs.link))
    if how == "replayed":
        # The ground station's own, newer, frame moves the stream's window past the recording.
        sign(gcs, KEY)
        gcs.send(gcs.link.param_request_read_encode(1, 1, b"ANGLE_MAX", -1))
        gcs.send(gcs.link.param_set_encode(1, 1, b"ANGLE_P", 12.0, mav.MAV_PARAM_TYPE_REAL32))
        gcs.wait_type("PARAM_VALUE", param_id="ANGLE_P")
        assert gcs.fw.param("ANGLE_P") == pytest.approx(12.0)
        gcs.msgs.clear()
    before = sum(refused())
    for f in frames:
        gcs.send_raw(f)
    gcs.run(3.0)
    assert sum(refused()) - before == len(frames)  # 100 % refused
    unchanged(gcs, 50.0)
    texts = gcs.texts()
    assert any(t.startswith("Signing: msg ") and "refused" in t for t in texts), texts
    assert len([t for t in texts if t.startswith("Signing:")]) <= 4  # rate-limited, coalesced


def test_signed_messages_act(gcs: Gcs) -> None:
    gcs.param_set("ANGLE_MAX", 21.0)
    m = gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    assert m.param_value == pytest.approx(21.0)
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 100000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert lib.mav_auth_stats().verified >= 2
    assert sum(refused()) == 0


def test_replay_of_an_accepted_frame(gcs: Gcs) -> None:
    raw = gcs.link.param_set_encode(1, 1, b"ANGLE_MAX", 22.0,
                                    mav.MAV_PARAM_TYPE_REAL32).pack(gcs.link)
    gcs.send_raw(raw)
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    gcs.param_set("ANGLE_MAX", 23.0)
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    gcs.send_raw(raw)  # the attacker's copy of the first set
    gcs.run(1.0)
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(23.0)
    assert refused()[lib.MAV_AUTH_REPLAY] == 1


def test_replay_after_reboot(gcs: Gcs) -> None:
    """The board's timestamp is persisted (every 10 s of signed traffic at most): a frame older
    than the last save is refused after a reboot, the key still holds."""
    raw = gcs.link.param_set_encode(1, 1, b"ANGLE_MAX", 24.0,
                                    mav.MAV_PARAM_TYPE_REAL32).pack(gcs.link)
    gcs.send_raw(raw)
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    gcs.param_set("ANGLE_P", 11.0)  # a newer frame, so the saved timestamp passes the recording
    gcs.wait_type("PARAM_VALUE", param_id="ANGLE_P")
    gcs.run(11.0)
    assert lib.mav_auth_stats().ts_saves >= 2
    g2 = Gcs(Firmware(imu="mpu9250"))  # reboot, EEPROM kept
    g2.fw.boot(0)
    g2.run(2.5)
    assert lib.mav_auth_key_set()
    g2.send_raw(raw)
    g2.run(1.0)
    assert g2.fw.param("ANGLE_MAX") == pytest.approx(33.0)  # defaults: nothing was saved
    assert lib.mav_auth_stats().refused[lib.MAV_AUTH_REPLAY] == 1


def test_read_only_requests_pass_unsigned(gcs: Gcs) -> None:
    sign(gcs, None)
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"ANGLE_MAX", -1))
    assert gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX").param_value == pytest.approx(33.0)
    gcs.send(gcs.link.mission_request_list_encode(1, 1, 0))
    gcs.wait_type("MISSION_COUNT")
    assert sum(refused()) == 0


def test_key_survives_reboot_and_is_never_sent(gcs: Gcs) -> None:
    gcs.run(0.5)  # background EEPROM writes (one byte per tick)
    g2 = Gcs(Firmware(imu="mpu9250"))
    g2.fw.boot(0)
    g2.run(2.5)
    assert lib.mav_auth_key_set()
    g2.param_set("ANGLE_MAX", 21.0)  # unsigned
    g2.run(1.0)
    assert g2.fw.param("ANGLE_MAX") == pytest.approx(33.0)
    assert g2.bytes_down > 0
    # The key is nowhere in what the board sends, nor in the parameter table.
    sent = b"".join(m.get_msgbuf() for m in g2.msgs)
    assert KEY not in sent and KEY[:8] not in sent
    assert all(b"SIGN" not in lib_name(i) for i in range(lib.PARAM_COUNT))


def lib_name(i: int) -> bytes:
    from megafc._fc import ffi

    out = ffi.new("char[17]")
    lib.param_name(i, out)
    return ffi.string(out)


def test_signed_clear_then_unsigned_acts(gcs: Gcs) -> None:
    gcs.send(gcs.link.setup_signing_encode(1, 1, [0] * 32, 0))  # MAVProxy's `signing remove`
    gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and m.text == "Signing key cleared")
    assert not lib.mav_auth_key_set()
    sign(gcs, None)
    gcs.param_set("ANGLE_MAX", 21.0)
    assert gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX").param_value == pytest.approx(21.0)


def test_new_key_only_when_signed_with_the_current_one(gcs: Gcs) -> None:
    gcs.send(gcs.link.setup_signing_encode(1, 1, list(OTHER), now_ts()))  # signed with KEY
    gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and "Signing key set" in m.text)
    sign(gcs, OTHER)
    gcs.param_set("ANGLE_MAX", 25.0)
    assert gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX").param_value == pytest.approx(25.0)


def test_signed_setup_without_key_is_refused() -> None:
    g = Gcs(boot())
    g.run(2.5)
    sign(g, KEY)
    g.send(g.link.setup_signing_encode(1, 1, list(KEY), now_ts()))
    g.run(0.5)
    assert not lib.mav_auth_key_set()
    assert lib.mav_auth_stats().refused[lib.MAV_AUTH_NO_KEY] == 1


def test_setup_refused_while_armed(gcs: Gcs) -> None:
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.send(gcs.link.setup_signing_encode(1, 1, [0] * 32, 0))
    gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and m.text == "Signing setup refused: armed")
    assert lib.mav_auth_key_set()


def test_stick_gesture_clears_the_key(gcs: Gcs) -> None:
    gcs.run(0.5)
    g2 = Gcs(Firmware(imu="mpu9250"))  # power cycle, then the gesture within the first minute
    g2.fw.boot(0)
    g2.run(2.5)
    assert lib.mav_auth_key_set()
    g2.rc.set([1000, 2000, 1000, 2000, 1500])  # roll left, pitch back, throttle low, yaw right
    g2.run(3.0)
    assert lib.mav_auth_key_set()  # 5 s hold needed
    g2.run(3.0)
    assert not lib.mav_auth_key_set()
    assert "Signing key cleared by stick gesture" in g2.texts()


def test_verification_keeps_the_loop_and_streams(gcs: Gcs) -> None:
    """Signed setpoints at 20 Hz: every one is either verified or dropped as busy (never acted on
    unverified), and the periodic streams keep their rates."""
    gcs.msgs.clear()
    for _ in range(100):
        gcs.send(gcs.link.param_set_encode(1, 1, b"ANGLE_P", 12.0, mav.MAV_PARAM_TYPE_REAL32))
        gcs.run(0.05)
    gcs.run(0.5)
    st = lib.mav_auth_stats()
    assert st.verified + st.refused[lib.MAV_AUTH_BUSY] == 100
    assert st.verified >= 90
    n_att = len(gcs.of_type("ATTITUDE"))
    assert n_att >= 0.9 * 50 * 5.5
    assert stats().rx_refused == st.refused[lib.MAV_AUTH_BUSY]
