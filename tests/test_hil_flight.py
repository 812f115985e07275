"""The real AVR image flies the hover scenario in simavr, and agrees with the SIL flight."""

from __future__ import annotations

import pytest

from megafc.hil import harness
from megafc.scenario.runner import RunConfig, run
from megafc.sil.backend import SilBackend

pytestmark = pytest.mark.skipif(harness.toolchain_missing() is not None,
                                reason=f"AVR toolchain or simavr missing: "
                                       f"{harness.toolchain_missing()}")

CFG = {"scenario": "hover", "duration": 2.0, "imu": "mpu6050", "seed": 3}


@pytest.fixture(scope="module")
def flights():
    from megafc.hil.backend import HilBackend

    hil_backend = HilBackend()
    try:
        hil = run(RunConfig(**CFG), hil_backend).report
    finally:
        hil_backend.close()
    sil = run(RunConfig(**CFG), SilBackend()).report
    return hil, sil


def test_avr_image_flies_hover(flights):
    hil, _ = flights
    assert hil["backend"] == "hil"
    assert hil["armed"] and not hil["crashed"]
    assert hil["final_state"] == "disarmed on the ground"
    assert hil["flight_seconds"] > 8.0
    for ax in ("roll", "pitch"):
        assert hil["attitude_rms_deg"][ax] < 0.5
        assert hil["estimate_error_rms_deg"][ax] < 0.25
    assert hil["loop_overruns"] == 0


def test_sil_and_hil_agree(flights):
    hil, sil = flights
    assert set(hil) == set(sil)  # one report format from either backend
    assert hil["final_state"] == sil["final_state"]
    assert abs(hil["flight_seconds"] - sil["flight_seconds"]) < 0.5
    assert abs(hil["altitude_rms_m"] - sil["altitude_rms_m"]) < 0.1
    for ax in ("roll", "pitch"):
        assert abs(hil["attitude_rms_deg"][ax] - sil["attitude_rms_deg"][ax]) < 0.1
