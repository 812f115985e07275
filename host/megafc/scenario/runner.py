"""The scenario runner: plant and pilot on the host, firmware behind a backend (SIL or HIL).

The plant and the firmware run in the lockstep of `scenario.lockstep` (shared with the SIL
server); the pilot moves the sticks at the receiver's frame rate and every tick becomes a row of
the flight log. Same scenario, seed and preset give the same flight on either backend.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from megafc.plant import ImuConfig, Quadrotor, SensorConfig, get_preset
from megafc.plant.sensors import MagConfig
from megafc.scenario import scenarios
from megafc.scenario.backend import FirmwareBackend
from megafc.scenario.fault_report import fault_fields, interventions
from megafc.scenario.fault_run import FaultRun
from megafc.scenario.lockstep import Lockstep
from megafc.scenario.log import FlightLog
from megafc.scenario.metrics import build_report
from megafc.scenario.pilot import Pilot, StickMap

RC_FRAME_US = 20_000  # the receiver sends a frame every 20 ms: sticks matter only then

ProgressFn = Callable[[float, float], None]


@dataclass
class RunConfig:
    scenario: str = "hover"
    preset: str = "thesis"
    seed: int = 1
    duration: float | None = None
    imu: str = "mpu9250"
    frame: str | None = None  # "x" or "plus"; None: the preset's
    params: dict[str, float] = field(default_factory=dict)
    soc: float | None = None  # state of charge at the start, 0..1; None: the scenario's
    mag: MagConfig | None = None  # another magnetometer distortion; None: the plant's


@dataclass
class RunResult:
    report: dict[str, Any]
    log: FlightLog


def prepare_backend(backend: FirmwareBackend, imu: str, sensors: SensorConfig, frame: str,
                    params: dict[str, float], optional: dict[str, float] | None = None,
                    unknown: list[str] | None = None) -> StickMap:
    """Boot the firmware for this vehicle and say how it reads the sticks.

    The vehicle starts level on the ground: the accelerometer level calibration a user does once
    after mounting the board (its trims would be in EEPROM) happens at this first boot.
    `optional` parameters are set where the firmware has them; the others go to `unknown`.
    """
    backend.boot(imu, sensors.mag.asa)
    backend.level_calibrate()
    backend.set_param("FRAME", 0.0 if frame == "x" else 1.0)
    for name, value in params.items():
        backend.set_param(name, value)
    for name, value in (optional or {}).items():
        try:
            backend.param(name)
        except (KeyError, ValueError):
            if unknown is not None:
                unknown.append(name)
            continue
        backend.set_param(name, value)
    return StickMap(backend.param("ANGLE_MAX"), backend.param("YAW_RATE_MAX"),
                    backend.param("RC_DEADBAND"))


def run(cfg: RunConfig, backend: FirmwareBackend,
        progress: ProgressFn | None = None) -> RunResult:
    scen = scenarios.build(cfg.scenario, cfg.duration)
    vehicle = get_preset(cfg.preset, cfg.frame)
    rng = np.random.default_rng(cfg.seed)
    sensors = SensorConfig(imu=ImuConfig(model="mpu9250" if cfg.imu == "mpu9250" else "mpu6050"))
    if cfg.mag is not None:
        sensors = SensorConfig(imu=sensors.imu, mag=cfg.mag)
    plant = Quadrotor(vehicle, rng, disturbance=scen.disturbance, sensors=sensors)
    if scen.initial_yaw_deg:
        plant.set_state(euler=(0.0, 0.0, math.radians(scen.initial_yaw_deg)))
    soc = scen.initial_soc if cfg.soc is None else cfg.soc
    if soc < 1.0:
        plant.battery.set_charge_used(vehicle.capacity_mah * (1.0 - soc))

    faults = FaultRun(scen.actions, backend, plant) if scen.actions else None
    optional = {k: v for k, v in scen.params_if_known.items() if k not in cfg.params}
    unknown: list[str] = []
    stick_map = prepare_backend(backend, cfg.imu, sensors, vehicle.frame, cfg.params,
                                optional, unknown)
    pilot = Pilot(scen.script, stick_map, hover_guess_us=plant.hover_pulse_us())
    log = FlightLog()
    total = sum(seg.duration for seg in scen.script)

    lock = Lockstep(plant, backend, sensors=faults.sensors if faults is not None else None)
    rows = log.rows
    phase_id = log.phase_id
    wall0 = time.perf_counter()
    next_progress = 1.0
    next_rc_us = 0
    widths: tuple[float, ...] = ()
    phase = 0

    def sticks(t_us: int) -> tuple[float, ...]:
        nonlocal next_rc_us, widths, phase
        if t_us >= next_rc_us:
            # The pilot moves the sticks at the receiver's frame rate (a person is slower still).
            next_rc_us += RC_FRAME_US
            st = plant.state
            widths = pilot.sticks(t_us * 1e-6, -st[2], -st[5], plant.on_ground,
                                  RC_FRAME_US * 1e-6)
            phase = phase_id(pilot.label)
        return widths if faults is None else faults.sticks(widths)

    while not pilot.done:
        esc = lock.step(sticks)
        t = lock.t_us * 1e-6
        st = plant.state  # x y z vx vy vz roll pitch yaw p q r; unchanged by the firmware tick
        alt = -st[2]
        s = backend.sample()
        rows.append((t, phase, st[6], st[7], st[8], st[9], st[10], st[11],
                     alt, pilot.target, -st[5], s[0], s[1], s[2], s[3], s[4], s[5],
                     esc[0], esc[1], esc[2], esc[3], plant.battery.voltage, s[7],
                     1.0 if s[6] else 0.0, 1.0 if plant.on_ground else 0.0, s[8], s[9],
                     s[10]))
        if faults is not None:
            faults.after_tick(t, pilot.label, alt, s)
            lock.esc = faults.esc(esc)  # what reaches the motors (the log keeps what was sent)
            if faults.finished(t):
                break
        elif plant.crashed:
            break
        if progress is not None and t >= next_progress:
            progress(t, total)
            next_progress += 1.0
    wall = time.perf_counter() - wall0
    log.freeze()
    report = build_report(cfg, backend, plant, log, wall)
    report["description"] = scen.description
    report["interventions"] = interventions(log)
    if faults is not None:
        report.update(fault_fields(faults, log, str(report["final_state"])))
        if unknown:
            report["params_unknown"] = unknown
    return RunResult(report, log)

