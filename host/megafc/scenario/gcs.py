"""MAVLink on the firmware's serial line during a scenario: senders and a telemetry reader.

A fault scenario has a ground station on the link from the start (sysid 255, HEARTBEAT at
1 Hz), and may have other peers (an offboard client, a hostile second sysid). They write real
MAVLink 2 frames (pymavlink's encoder) into the backend's UART; the backend paces them at the
line rate. The firmware's answers are read back from the same line: only the few message types
a scenario judges by (STATUSTEXT, COMMAND_ACK, PARAM_VALUE) are decoded, the rest of the stream
is skipped by its header, which keeps the reader cheap at 250 calls per simulated second.
"""

from __future__ import annotations

import math
import os
from typing import Any, NamedTuple

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import common as mavlink2

from megafc._fc import lib

mav = mavlink2
GCS_SYSID = 255
GCS_COMPID = mav.MAV_COMP_ID_MISSIONPLANNER
VEHICLE = (1, 1)  # target system, component (MAV_SYSID default)

MSG_STATUSTEXT = mav.MAVLINK_MSG_ID_STATUSTEXT
MSG_COMMAND_ACK = mav.MAVLINK_MSG_ID_COMMAND_ACK
MSG_PARAM_VALUE = mav.MAVLINK_MSG_ID_PARAM_VALUE
WATCHED = frozenset((MSG_STATUSTEXT, MSG_COMMAND_ACK, MSG_PARAM_VALUE))
STX_V2 = 0xFD
HEADER_V2 = 10
CRC_LEN = 2
SIGNATURE_LEN = 13


class _Sink:
    def write(self, b: bytes) -> None:  # pymavlink insists on a file; frames are packed only
        del b


class Peer:
    """One MAVLink sender on the line: a ground station or any other system."""

    def __init__(self, sysid: int = GCS_SYSID, compid: int = GCS_COMPID) -> None:
        self.sysid = sysid
        self.mav = mavlink2.MAVLink(_Sink(), srcSystem=sysid, srcComponent=compid)

    def pack(self, msg: Any) -> bytes:
        return bytes(msg.pack(self.mav))

    def heartbeat(self) -> bytes:
        return self.pack(self.mav.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                                   0, 0, mav.MAV_STATE_ACTIVE))

    def command(self, cmd: int, *params: float) -> bytes:
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        return self.pack(self.mav.command_long_encode(*VEHICLE, cmd, 0, *p[:7]))

    def param_set(self, name: str, value: float) -> bytes:
        return self.pack(self.mav.param_set_encode(*VEHICLE, name.encode(), float(value),
                                                   mav.MAV_PARAM_TYPE_REAL32))

    def set_mode_offboard(self) -> bytes:
        """DO_SET_MODE with the firmware's offboard mode (ArduCopter's GUIDED_NOGPS, 20)."""
        return self.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                            lib.FC_MODE_OFFBOARD)

    def attitude_target(self, roll: float, pitch: float, yaw_rate: float, thrust: float
                        ) -> bytes:
        """SET_ATTITUDE_TARGET: roll/pitch from the quaternion, body yaw rate, thrust 0..1."""
        cr, sr = math.cos(roll / 2), math.sin(roll / 2)
        cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
        q = [cr * cp, sr * cp, cr * sp, -sr * sp]  # ZYX with yaw 0
        mask = 0x03  # ignore body roll and pitch rates; yaw rate used
        return self.pack(self.mav.set_attitude_target_encode(0, *VEHICLE, mask, q, 0.0, 0.0,
                                                             yaw_rate, thrust))


class Message(NamedTuple):
    t: float  # s, simulated time the frame finished arriving
    msgid: int
    fields: dict[str, Any]

    def describe(self) -> str:
        f = self.fields
        if self.msgid == MSG_STATUSTEXT:
            return f"STATUSTEXT[{f['severity']}] {f['text']}"
        if self.msgid == MSG_COMMAND_ACK:
            cmd, res = _enum("MAV_CMD", f["command"]), _enum("MAV_RESULT", f["result"])
            return f"COMMAND_ACK {cmd} {res}"
        return f"PARAM_VALUE {f['param_id']}={f['param_value']:g}"


def _enum(kind: str, value: int) -> str:
    entry = mav.enums.get(kind, {}).get(value)
    name = entry.name if entry is not None else str(value)
    return name.removeprefix(kind + "_")


class TelemetryReader:
    """Frames out of the firmware's byte stream; decodes the watched ones (CRC checked)."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._dec = mavlink2.MAVLink(_Sink())
        self._dec.robust_parsing = True
        self.messages: list[Message] = []
        self.bad_frames = 0

    def feed(self, data: bytes, t: float) -> list[Message]:
        if not data:
            return []
        buf = self._buf
        buf += data
        out: list[Message] = []
        i = 0
        n = len(buf)
        while True:
            j = buf.find(STX_V2, i)
            if j < 0:
                i = n
                break
            if n - j < HEADER_V2:
                i = j
                break
            flen = HEADER_V2 + buf[j + 1] + CRC_LEN + (SIGNATURE_LEN if buf[j + 2] & 1 else 0)
            if n - j < flen:
                i = j
                break
            msgid = buf[j + 7] | (buf[j + 8] << 8) | (buf[j + 9] << 16)
            if msgid in WATCHED:
                msg = self._decode(bytes(buf[j:j + flen]))
                if msg is None:  # not a frame after all (an 0xFD inside a payload): resync
                    self.bad_frames += 1
                    i = j + 1
                    continue
                m = Message(t, msgid, _fields(msg))
                out.append(m)
            elif n > j + flen and buf[j + flen] != STX_V2:
                # Unchecked, and no frame follows it: a false start (0xFD in a payload or
                # line noise), so look for the next start byte instead of skipping.
                i = j + 1
                continue
            i = j + flen
        del buf[:i]
        self.messages.extend(out)
        return out

    def _decode(self, frame: bytes) -> Any:
        try:
            return self._dec.decode(bytearray(frame))
        except mavlink2.MAVError:
            return None


def _fields(msg: Any) -> dict[str, Any]:
    d = msg.to_dict()
    d.pop("mavpackettype", None)
    if "text" in d and isinstance(d["text"], bytes):
        d["text"] = d["text"].decode(errors="replace")
    if "param_id" in d and isinstance(d["param_id"], bytes):
        d["param_id"] = d["param_id"].decode(errors="replace")
    return d
