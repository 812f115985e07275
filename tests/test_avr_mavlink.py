"""The AVR image's MAVLink link in simavr: what a ground station sees on the board's UART.

The native tests cover the protocol in depth; these check what only the real image can get
wrong: the PROGMEM message table, the 24-bit message id, the UART rings and their pacing.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from megafc.hil import harness
from megafc.sil.native import Firmware

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")


class AvrGcs:
    def __init__(self, h: harness.Hil) -> None:
        self.h = h
        self.link = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        self.link.robust_parsing = True
        self.msgs: list = []

    def send(self, msg) -> None:
        self.h.uart_rx(msg.pack(self.link))

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / 0.05)):
            self.h.run_us(50_000)
            for m in self.link.parse_buffer(self.h.uart_tx()) or []:
                self.msgs.append(m)

    def of(self, name: str) -> list:
        return [m for m in self.msgs if m.get_type() == name]


@pytest.fixture(scope="module")
def gcs():
    harness.build()
    h = harness.Hil()
    h.still_mpu6050()
    h.rc(1500, 1500, 1000, 1500)
    g = AvrGcs(h)
    g.run(2.5)  # boot, calibration; the ground station sends nothing before the first HEARTBEAT
    yield g
    h.close()


def test_heartbeat_identifies_a_quadrotor(gcs):
    hb = [m for m in gcs.of("HEARTBEAT") if m.get_srcComponent() == 1]
    assert len(hb) >= 2
    assert hb[-1].get_srcSystem() == 1
    assert hb[-1].type == mavlink2.MAV_TYPE_QUADROTOR
    assert hb[-1].autopilot == mavlink2.MAV_AUTOPILOT_GENERIC
    assert not gcs.of("BAD_DATA")


def test_full_parameter_download_matches_the_table(gcs):
    gcs.msgs.clear()
    gcs.send(gcs.link.param_request_list_encode(1, 1))
    gcs.run(1.0)
    pv = gcs.of("PARAM_VALUE")
    names = Firmware.param_names_static()
    assert {m.param_index for m in pv} == set(range(len(names)))
    assert all(m.param_count == len(names) for m in pv)
    by_index = {m.param_index: m for m in pv}
    assert [by_index[i].param_id for i in range(len(names))] == names
    assert by_index[names.index("ESC_MAX")].param_value == 1800.0


def test_bad_set_changes_nothing_and_says_why(gcs):
    gcs.msgs.clear()
    gcs.send(gcs.link.param_set_encode(1, 1, b"RATE_RP_P", math.nan,
                                       mavlink2.MAV_PARAM_TYPE_REAL32))
    gcs.run(0.3)
    (pv,) = [m for m in gcs.of("PARAM_VALUE") if m.param_id == "RATE_RP_P"]
    assert pv.param_value == 2.0
    assert any("not a finite number" in m.text for m in gcs.of("STATUSTEXT"))
    gcs.msgs.clear()
    gcs.send(gcs.link.param_set_encode(1, 1, b"RATE_RP_P", 1.5, mavlink2.MAV_PARAM_TYPE_REAL32))
    gcs.run(0.3)
    (pv,) = [m for m in gcs.of("PARAM_VALUE") if m.param_id == "RATE_RP_P"]
    assert pv.param_value == 1.5


def test_unknown_command_gets_unsupported_ack(gcs):
    gcs.msgs.clear()
    gcs.send(gcs.link.command_long_encode(1, 1, mavlink2.MAV_CMD_NAV_LOITER_UNLIM, 0,
                                          0, 0, 0, 0, 0, 0, 0))
    gcs.run(0.2)
    (ack,) = gcs.of("COMMAND_ACK")
    assert ack.command == mavlink2.MAV_CMD_NAV_LOITER_UNLIM
    assert ack.result == mavlink2.MAV_RESULT_UNSUPPORTED


def test_streams_at_their_rates_without_overruns(gcs):
    gcs.msgs.clear()
    o0 = gcs.h.fc_uint("overruns")
    gcs.run(2.0)
    assert len(gcs.of("ATTITUDE")) == pytest.approx(100, abs=3)
    for name in ("SYS_STATUS", "RAW_IMU", "RC_CHANNELS", "SERVO_OUTPUT_RAW"):
        assert len(gcs.of(name)) == pytest.approx(20, abs=2), name
    assert gcs.h.fc_uint("overruns") == o0
