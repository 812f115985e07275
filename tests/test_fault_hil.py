"""Fault scenarios on the real AVR image in simavr: receiver loss and a dead IMU.

The same scenario runner and faults as in SIL; the receiver stops its pulses at the harness
(`rc 0 0 0 0 0`), the MPU stops answering its address (`i2c_dev 104 0`). The goals are the SIL
ones: rx-loss lands (touchdown <= 1.0 m/s, detected <= 250 ms, motors off <= 1.5 s after
touchdown) and ends disarmed on the ground; imu-fail ends disarmed with no climb.
"""

from __future__ import annotations

from typing import Any

import pytest

from megafc.hil import harness
from megafc.scenario.runner import RunConfig, run

pytestmark = pytest.mark.skipif(harness.toolchain_missing() is not None,
                                reason=f"AVR toolchain or simavr missing: "
                                       f"{harness.toolchain_missing()}")

SEED = 3
_flights: dict[str, dict[str, Any]] = {}


def hil_flight(scenario: str) -> dict[str, Any]:
    if scenario not in _flights:
        from megafc.hil.backend import HilBackend

        backend = HilBackend()
        try:
            _flights[scenario] = run(RunConfig(scenario=scenario, seed=SEED), backend).report
        finally:
            backend.close()
    return _flights[scenario]


def _story(rep: dict[str, Any]) -> str:
    return (f"{rep['scenario']} (hil): final {rep['final_state']!r}, touchdown "
            f"{rep['touchdown_speed_mps']} m/s, firmware: {rep['faults'][0]['action']}")


def test_rx_loss_lands_on_the_avr_image() -> None:
    rep = hil_flight("rx-loss")
    assert rep["backend"] == "hil"
    rec = rep["faults"][0]
    assert rec["injected_s"] is not None
    assert rec["detected_ms"] is not None and rec["detected_ms"] <= 250, _story(rep)
    assert not rep["crashed"] and rep["final_state"] == "disarmed on the ground", _story(rep)
    assert rep["touchdown_speed_mps"] is not None and rep["touchdown_speed_mps"] <= 1.0, \
        _story(rep)
    off = rep["motors_off_after_touchdown_s"]
    assert off is not None and off <= 1.5, _story(rep)


def test_imu_fail_disarms_on_the_avr_image() -> None:
    rep = hil_flight("imu-fail")
    rec = rep["faults"][0]
    assert rec["injected_s"] is not None
    assert rec["detected_ms"] is not None, _story(rep)  # the firmware noticed
    assert not rep["armed_at_end"], _story(rep)
    assert rep["max_alt_above_injection_m"] <= 0.5, _story(rep)
