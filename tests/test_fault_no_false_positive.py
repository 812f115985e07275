"""No false alarms: the nominal scenarios over 20 seeds each see no failsafe, no crash check
and no disarm the pilot did not ask for.

The flights alternate the presets (odd seeds thesis, even q450) and run in two worker
processes (the machine's two cores): 80 flights, about 7,500 simulated seconds. The firmware's
failsafe phase, arming state and sensor health are read every tick (report `interventions`).
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import pytest

from megafc.scenario.runner import RunConfig, run
from megafc.sil.backend import SilBackend

SEEDS = range(1, 21)
SCENARIOS = ("hover", "steps", "gusts", "battery")


def _fly(args: tuple[str, int]) -> dict[str, Any]:
    scenario, seed = args
    preset = "thesis" if seed % 2 else "q450"
    rep = run(RunConfig(scenario=scenario, preset=preset, seed=seed), SilBackend()).report
    return {k: rep[k] for k in ("scenario", "preset", "seed", "crashed", "final_state",
                                "interventions", "sim_seconds", "wall_seconds")}


@pytest.fixture(scope="module")
def flights() -> list[dict[str, Any]]:
    jobs = [(sc, seed) for sc in SCENARIOS for seed in SEEDS]
    workers = max(1, min(2, os.cpu_count() or 1))
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as ex:
        return list(ex.map(_fly, jobs))


def _label(r: dict[str, Any]) -> str:
    return f"{r['scenario']}/{r['preset']}/seed {r['seed']}: {r['interventions']}"


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_no_failsafe_crash_check_or_disarm(flights: list[dict[str, Any]], scenario: str) -> None:
    mine = [r for r in flights if r["scenario"] == scenario]
    assert len(mine) == len(SEEDS)
    bad = [_label(r) for r in mine
           if r["interventions"]["failsafes"] or r["interventions"]["disarms_by_firmware"]]
    assert not bad, "\n".join(bad)
    for r in mine:
        assert not r["crashed"] and r["final_state"] == "disarmed on the ground", _label(r)
