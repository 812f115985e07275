"""Plant step timing: ``python3 -m megafc.plant.bench``.

Flies open-loop at hover pulses with gusts and actuator noise on, re-placing the vehicle in
the air every simulated second so it never crashes (a crashed plant is frozen and would
time as free). Prints the median of several runs in microseconds per 1 ms plant step.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from .quadrotor import Quadrotor
from .vehicle import get_preset


def time_per_step(steps_per_call: int, seconds: int = 20, preset: str = "q450") -> float:
    plant = Quadrotor(get_preset(preset), np.random.default_rng(0))
    pulses = (plant.hover_pulse_us(),) * 4
    w = plant.hover_rotor_speed()
    calls = 1000 // steps_per_call
    total = 0.0
    for _ in range(seconds):
        plant.set_state(pos=(0.0, 0.0, -10.0), rotor_speeds=(w, w, w, w))
        t0 = time.perf_counter()
        for _ in range(calls):
            plant.advance(pulses, steps_per_call)
        total += time.perf_counter() - t0
        assert not plant.crashed and not plant.on_ground, plant.crash_reason
    return total / (seconds * 1000) * 1e6


def main() -> None:
    for n in (1, 4):
        runs = [time_per_step(n) for _ in range(5)]
        print(f"advance(esc, {n}): {statistics.median(runs):.2f} us per 1 ms step "
              f"(median of 5; {1000.0 / statistics.median(runs):.0f}x real time plant-only)")


if __name__ == "__main__":
    main()
