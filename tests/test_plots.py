"""What the plots read: vehicle time, arming events, axis ranges of plausible data."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc.link.tlog import TlogWriter
from megafc.tools.plot import _limits, armed_changes, read_tlog


def test_tlog_is_read_in_vehicle_time_with_armed_spans_from_events(tmp_path: Path):
    path = tmp_path / "f.tlog"
    w = TlogWriter(path)
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    wall = 1_700_000_000.0

    def put(msg: mavlink2.MAVLink_message, t: float) -> None:
        w.write(bytes(msg.pack(mav)), t)

    for i in range(100):  # ATTITUDE every 20 ms of vehicle time ...
        boot_ms = 1000 + 20 * i
        # ... recorded in bursts: the link held frames back and delivered them late
        recorded = wall + (0.0 if i < 50 else 3.0) + 0.001 * i
        put(mav.attitude_encode(boot_ms, 0, 0, 0, 0, 0, 0), recorded)
        if i == 25:
            put(mav.statustext_encode(mavlink2.MAV_SEVERITY_INFO, b"Armed"), recorded)
        if i == 75:
            put(mav.statustext_encode(mavlink2.MAV_SEVERITY_INFO, b"Disarmed"), recorded)
        if i % 50 == 10:  # the 1 Hz heartbeat says "disarmed" throughout: events win
            put(mav.heartbeat_encode(mavlink2.MAV_TYPE_QUADROTOR,
                                     mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0, 3), recorded)
    w.close()
    s = read_tlog(path)
    ts = [t for t, _ in s["ATTITUDE"]]
    assert ts == pytest.approx([1.0 + 0.02 * i for i in range(100)])
    assert armed_changes(s) == [(pytest.approx(1.5), True), (pytest.approx(2.5), False)]


def test_axis_limits_ignore_implausible_readings():
    lo, hi = _limits([0.0, 12.6, 12.0, 12.3, float("nan")], 1.0, 60.0, pad=0.05)
    assert 11.9 < lo < 12.0 and 12.6 < hi < 12.7
    assert _limits([0.0, 65.535], 1.0, 60.0, pad=0.05) is None
