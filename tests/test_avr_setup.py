"""Setup commands on the AVR image in simavr: the motor test on the real ESC pins (and its stop)
and the reboot through the watchdog -- what only the board's build can get wrong."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink2
from test_avr_mavlink import AvrGcs

from megafc.hil import harness

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")


@pytest.fixture(scope="module")
def gcs():
    harness.build()
    h = harness.Hil()
    h.still_mpu6050(noise=False)
    h.rc(1500, 1500, 1000, 1500)
    g = AvrGcs(h)
    g.run(2.5)
    yield g
    h.close()


def heartbeat(g: AvrGcs) -> None:
    g.send(g.link.heartbeat_encode(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0))


def test_motor_test_on_the_esc_pins_then_1000(gcs):
    heartbeat(gcs)
    gcs.run(0.1)
    gcs.msgs.clear()
    gcs.send(gcs.link.command_long_encode(1, 1, mavlink2.MAV_CMD_DO_MOTOR_TEST, 0,
                                          3, 0, 12, 0.6, 0, 0, 0))
    gcs.run(0.3)
    (ack,) = gcs.of("COMMAND_ACK")
    assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
    gcs.h.esc_stats()
    gcs.run(0.1)
    st = gcs.h.esc_stats()
    assert [round(s["wmax"]) for s in st] == [1000, 1000, 1120, 1000]
    gcs.run(0.5)
    gcs.h.esc_stats()
    gcs.run(0.1)
    assert [round(s["wmax"]) for s in gcs.h.esc_stats()] == [1000, 1000, 1000, 1000]
    assert any(m.text == "Motor test ended: done, 1000 us" for m in gcs.of("STATUSTEXT"))


def test_reboot_through_the_watchdog(gcs):
    gcs.msgs.clear()
    gcs.send(gcs.link.command_long_encode(1, 1, mavlink2.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 0,
                                          1, 0, 0, 0, 0, 0, 0))
    gcs.run(1.0)
    (ack,) = gcs.of("COMMAND_ACK")
    assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
    texts = [m.text for m in gcs.of("STATUSTEXT")]
    assert "Rebooting" in texts and "megafc booted" in texts, texts
    assert texts.index("megafc booted") > texts.index("Rebooting")
