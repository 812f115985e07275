#!/usr/bin/env python3
"""Seed corpus of the mavlink target: a valid frame of every message the firmware handles
(several commands each), unsigned and signed with the fuzz key (fuzz_common.h), each behind the
set-up byte the target reads first. Usage: make_seeds.py OUTDIR."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

FUZZ_KEY = bytes([0x6D, 0x65, 0x67, 0x61, 0x66, 0x63, 0x2D, 0x66, 0x75, 0x7A, 0x7A, 0x2D, 0x6B,
                  0x65, 0x79, 0x21, *range(16)])


def messages(L: mavlink2.MAVLink) -> list[tuple[str, object]]:
    m = mavlink2
    cmds = [
        ("arm", m.MAV_CMD_COMPONENT_ARM_DISARM, [1, 0, 0, 0, 0, 0, 0]),
        ("disarm_force", m.MAV_CMD_COMPONENT_ARM_DISARM, [0, 21196, 0, 0, 0, 0, 0]),
        ("gyro_cal", m.MAV_CMD_PREFLIGHT_CALIBRATION, [1, 0, 0, 0, 0, 0, 0]),
        ("level_cal", m.MAV_CMD_PREFLIGHT_CALIBRATION, [0, 0, 0, 0, 2, 0, 0]),
        ("save", m.MAV_CMD_PREFLIGHT_STORAGE, [1, 0, 0, 0, 0, 0, 0]),
        ("load", m.MAV_CMD_PREFLIGHT_STORAGE, [0, 0, 0, 0, 0, 0, 0]),
        ("reset", m.MAV_CMD_PREFLIGHT_STORAGE, [2, 0, 0, 0, 0, 0, 0]),
        ("request", m.MAV_CMD_REQUEST_MESSAGE, [148, 0, 0, 0, 0, 0, 0]),
        ("caps", m.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, [1, 0, 0, 0, 0, 0, 0]),
        ("interval", m.MAV_CMD_SET_MESSAGE_INTERVAL, [30, 20000, 0, 0, 0, 0, 0]),
        ("interval_hb", m.MAV_CMD_SET_MESSAGE_INTERVAL, [0, 1e10, 0, 0, 0, 0, 0]),
        ("get_interval", m.MAV_CMD_GET_MESSAGE_INTERVAL, [30, 0, 0, 0, 0, 0, 0]),
        ("set_mode", m.MAV_CMD_DO_SET_MODE, [1, 1, 0, 0, 0, 0, 0]),
        ("unknown", 31000, [0, 0, 0, 0, 0, 0, 0]),
    ]
    out: list[tuple[str, object]] = [
        ("heartbeat", L.heartbeat_encode(6, 8, 0, 0, 0)),
        ("set_mode", L.set_mode_encode(1, 1, 1)),
        ("param_read", L.param_request_read_encode(1, 1, b"ANGLE_MAX", -1)),
        ("param_read_idx", L.param_request_read_encode(1, 1, b"", 3)),
        ("param_list", L.param_request_list_encode(1, 1)),
        ("param_set", L.param_set_encode(1, 1, b"ANGLE_MAX", 21.0, m.MAV_PARAM_TYPE_REAL32)),
        ("param_set_int", L.param_set_encode(1, 1, b"ESC_IDLE", 1150, m.MAV_PARAM_TYPE_INT32)),
        ("mission_list", L.mission_request_list_encode(1, 1, 0)),
        ("data_stream", L.request_data_stream_encode(1, 1, 0, 20, 1)),
        ("rc_override", L.rc_channels_override_encode(1, 1, *([1500] * 8))),
        ("attitude_target", L.set_attitude_target_encode(0, 1, 1, 0, [1, 0, 0, 0], 0, 0, 0,
                                                          0.5)),
        ("setup_signing", L.setup_signing_encode(1, 1, list(FUZZ_KEY), 5000)),
        ("clear_signing", L.setup_signing_encode(1, 1, [0] * 32, 0)),
    ]
    for name, cmd, p in cmds:
        out.append((f"cmd_long_{name}", L.command_long_encode(1, 1, cmd, 0, *p)))
        out.append((f"cmd_int_{name}", L.command_int_encode(1, 1, 0, cmd, 0, 0, p[0], p[1], p[2],
                                                            p[3], int(p[4]), int(p[5]), p[6])))
    return out


def main(argv: list[str]) -> int:
    outdir = Path(argv[1])
    outdir.mkdir(parents=True, exist_ok=True)
    plain = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    signed = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    signed.signing.secret_key = FUZZ_KEY
    signed.signing.sign_outgoing = True
    signed.signing.timestamp = 2000
    n = 0
    for name, msg in messages(plain):
        frame = msg.pack(plain)  # type: ignore[attr-defined]
        for mode in (0x00, 0x02):
            (outdir / f"{name}_m{mode}").write_bytes(bytes([mode]) + frame)
            n += 1
    for name, msg in messages(signed):
        frame = msg.pack(signed)  # type: ignore[attr-defined]
        (outdir / f"{name}_signed").write_bytes(bytes([0x03]) + frame)
        n += 1
    # a session: arm, offboard, setpoints, disarm (unsigned, receiver present)
    L = plain
    m = mavlink2
    seq = [L.command_long_encode(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
           L.set_mode_encode(1, 1, 1),
           *[L.set_attitude_target_encode(0, 1, 1, 0, [1, 0, 0, 0], 0, 0, 0, 0.5)] * 5,
           L.command_long_encode(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)]
    (outdir / "session_m2").write_bytes(bytes([2]) + b"".join(x.pack(L) for x in seq))
    print(f"{n + 1} seeds in {outdir}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
