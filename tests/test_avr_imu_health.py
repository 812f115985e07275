"""IMU health on the real AVR image in simavr: a faulted MPU on the ground is re-initialised
(bus recovery with the TWI off, WHO_AM_I, reset, configuration, staged over ticks) and the
fault clears on good data; the loop never stalls meanwhile."""

from __future__ import annotations

import pytest

from megafc.hil import harness

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")

ARM_ARMED = 2
LED_READY, LED_FAULT = 1, 4


@pytest.fixture(scope="module", autouse=True)
def _built() -> None:
    harness.build()


def test_reinit_on_the_ground_and_clear_on_good_data() -> None:
    with harness.Hil() as h:
        h.still_mpu6050()
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(3_000_000)
        assert h.fc_uint("calibrating") == 0 and h.fc_uint("led_state") == LED_READY
        h.i2c_dev(0x68, False)  # the chip drops off the bus ...
        h.run_us(300_000)
        assert h.fc_uint("imuh.fault") == 1 and h.fc_uint("led_state") == LED_FAULT
        h.i2c_dev(0x68, True)  # ... and comes back reset: its configuration is gone
        h.i2c_set(0x68, 0x1B, bytes([0, 0]))
        t0 = h.fc_uint("ticks")
        h.run_us(3_500_000)
        assert h.fc_uint("mpu.reinits") >= 1
        assert h.i2c_get(0x68, 0x1B, 2) == bytes([0x08, 0x10])  # +-500 deg/s, +-8 g again
        assert h.fc_uint("imuh.fault") == 0
        assert h.fc_uint("led_state") == LED_READY  # recalibrated
        ticks = h.fc_uint("ticks") - t0
        assert ticks >= 3_500_000 // 4000 - 30, ticks  # the 100 ms chip reset did not stall it
        st = h.stats()
        assert int(st["resets"]) == 0, st
        h.rc(1500, 1500, 1000, 1000)
        h.run_us(1_300_000)
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(500_000)
        assert h.fc_uint("arm.state") == ARM_ARMED
