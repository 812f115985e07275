"""Boots the real AVR image in simavr (sim_hil harness) and checks the HAL end to end:
ESC pulses on the four pins, receiver pulses decoded through the PCINT ISR, no crash or reset,
no motor output without an IMU, and with a virtual MPU6050 on TWI the normal arming path."""

from __future__ import annotations

import pytest

from megafc.hil import harness

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")

ARM_ARMED = 2
MPU_OK = 0
MPU_ERR_ABSENT = 1
FLASH_BYTES = 256 * 1024


@pytest.fixture(scope="module", autouse=True)
def _built() -> None:
    harness.build()


@pytest.fixture()
def hil():
    h = harness.Hil()
    yield h
    h.close()


def _assert_alive(h: harness.Hil) -> dict[str, str]:
    st = h.stats()
    assert st["state"] in ("running", "sleeping"), st
    assert int(st["resets"]) == 0, st
    assert int(st["pc"], 16) < FLASH_BYTES, st
    return st


def test_esc_pins_carry_1000us_every_4ms(hil: harness.Hil) -> None:
    hil.run_us(200_000)  # boot
    hil.esc_stats()  # start a clean window
    hil.run_us(1_000_000)
    for m, s in enumerate(hil.esc_stats(), start=1):
        assert 245 <= s["n"] <= 255, (m, s)
        assert 998.0 <= s["wmin"] and s["wmax"] <= 1002.0, (m, s)
        assert 3996.0 <= s["pmin"] and s["pmax"] <= 4004.0, (m, s)
    _assert_alive(hil)


def test_loop_keeps_ticking_without_crash(hil: harness.Hil) -> None:
    hil.run_us(200_000)
    t0 = hil.fc_uint("ticks")
    hil.run_us(1_000_000)
    t1 = hil.fc_uint("ticks")
    assert 245 <= t1 - t0 <= 255  # 250 Hz, one tick per ESC frame
    st = _assert_alive(hil)
    # the harness and the firmware agree on missed frames (how many is a bench figure)
    assert int(st["overruns"]) == hil.fc_uint("overruns"), st


# The pin-change ISR stamps an edge when it runs: another ISR in progress (the UART's, ~100
# cycles; the TWI's, ~50) delays the stamp by up to ~6 us. Which edge that hits moves with the
# code layout (the 50 Hz ATTITUDE stream is locked to the 20 ms receiver frame), so the bound
# is the latency.
RC_STAMP_TOL_US = 8


def test_receiver_pulses_decoded_by_isr(hil: harness.Hil) -> None:
    widths = (1200, 1400, 1600, 1800)
    hil.rc(*widths, 0)
    hil.run_us(300_000)
    got = hil.fc_u16s("rc.width_us")[:4]
    for want, w in zip(widths, got, strict=False):
        assert abs(w - want) <= RC_STAMP_TOL_US, (widths, got)
    hil.rc(1100, 1900, 1500, 1250, 1700)
    hil.run_us(100_000)
    got = hil.fc_u16s("rc.width_us")
    for want, w in zip((1100, 1900, 1500, 1250, 1700), got, strict=False):
        assert abs(w - want) <= RC_STAMP_TOL_US, got
    assert hil.fc_uint("rc.glitches") == 0
    _assert_alive(hil)


def test_no_imu_motors_stay_off_through_arming_gesture(hil: harness.Hil) -> None:
    hil.rc(1500, 1500, 1000, 1500)
    hil.run_us(3_000_000)
    assert hil.fc_uint("imu_status") == MPU_ERR_ABSENT
    hil.esc_stats()
    hil.rc(1500, 1500, 1000, 1000)  # throttle low + yaw left
    hil.run_us(1_500_000)
    hil.rc(1500, 1500, 1000, 1500)  # yaw back to centre: would arm
    hil.run_us(1_500_000)
    hil.rc(1500, 1500, 1400, 1500)  # and some throttle
    hil.run_us(500_000)
    assert hil.fc_uint("arm.state") != ARM_ARMED
    for s in hil.esc_stats():
        assert s["n"] > 800 and s["wmax"] <= 1002.0, s
    _assert_alive(hil)


def test_virtual_imu_on_twi_and_arming_path(hil: harness.Hil) -> None:
    hil.still_mpu6050()
    hil.rc(1500, 1500, 1000, 1500)
    hil.run_us(300_000)
    assert hil.fc_uint("imu_status") == MPU_OK
    hil.run_us(5_000_000)  # gyro calibration at start-up
    assert hil.fc_uint("calibrating") == 0
    hil.rc(1500, 1500, 1000, 1000)
    hil.run_us(1_500_000)  # the gesture is held for ARM_HOLD (1 s) before it counts
    hil.rc(1500, 1500, 1000, 1500)
    hil.run_us(1_000_000)
    assert hil.fc_uint("arm.state") == ARM_ARMED
    hil.esc_stats()
    hil.run_us(200_000)
    for s in hil.esc_stats():
        assert s["wmin"] >= 1050.0, s  # idle spin, no longer the stop pulse
    _assert_alive(hil)  # loop time when armed is a bench figure (megafc bench), not a test
