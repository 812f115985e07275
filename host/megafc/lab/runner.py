"""One lab flight: plant + firmware (SIL) in lockstep, a controller flying it over MAVLink.

The runner owns everything that is not the controller's: boot and calibration, arming by a
ground-station command (the receiver sits on the pins, sticks centred, throttle low, as on a
field), the switch to offboard, the take-off to the trajectory's start (a minimum-jerk climb
flown by the same controller), the trajectory, the landing and the disarm. The controller only
turns feedback and a reference into a setpoint, at its own rate.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from megafc.lab import controllers, trajectory
from megafc.lab.controllers.base import ThrustModel
from megafc.lab.feedback import FEEDBACK
from megafc.lab.link import OFFBOARD_MODE, LabLink, mav
from megafc.plant import Quadrotor, SensorConfig, get_preset
from megafc.plant.disturbance import DisturbanceConfig
from megafc.scenario.runner import PLANT_STEPS_PER_TICK, TICK_US, prepare_backend
from megafc.sil.backend import SilBackend

STICKS = (1500.0, 1500.0, 1000.0, 1500.0)  # receiver present, sticks centred, throttle low
TAKEOFF_S = 4.0
SETTLE_S = 1.5
ProgressFn = Callable[[float, float], None]


def wind(name: str, mass: float) -> DisturbanceConfig:
    """Named winds: the plant's default gusts, strong wind (1 N gusts + 0.6 N steady push,
    scaled to the airframe's weight from the thesis's 1 kg), or none."""
    base = DisturbanceConfig()
    if name == "thesis":
        return base
    if name == "strong":
        s = mass / 1.0
        return DisturbanceConfig(gust_sigma_xy=1.0 * s, gust_sigma_z=0.3 * s,
                                 gust_period=base.gust_period, mean_force=(0.6 * s, 0.0, 0.0),
                                 actuator_noise=base.actuator_noise)
    if name == "none":
        return DisturbanceConfig.none()
    raise ValueError(f"unknown wind {name!r} (thesis, strong, none)")


WINDS = ("thesis", "strong", "none")


@dataclass
class LabConfig:
    trajectory: str = "helix"
    controller: str = "pid"
    preset: str = "thesis"
    wind: str = "thesis"
    feedback: str = "mocap"
    seed: int = 1


@dataclass
class LabLog:
    t: list[float] = field(default_factory=list)
    ref: list[np.ndarray] = field(default_factory=list)
    pos: list[np.ndarray] = field(default_factory=list)
    tilt: list[float] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)


class LabError(RuntimeError):
    """The firmware refused a step the runner needs (arming, offboard)."""


def fly(cfg: LabConfig, progress: ProgressFn | None = None) -> tuple[dict[str, object], LabLog]:
    traj = trajectory.build(cfg.trajectory)
    vehicle = get_preset(cfg.preset)
    rng = np.random.default_rng(cfg.seed)
    sensors = SensorConfig()
    plant = Quadrotor(vehicle, rng, disturbance=wind(cfg.wind, vehicle.mass), sensors=sensors)
    backend = SilBackend()
    prepare_backend(backend, "mpu9250", sensors, vehicle.frame, {})
    link = LabLink(backend)
    model = ThrustModel.of(vehicle, backend.param("BAT_V_REF"))
    model = ThrustModel(model.mass, model.gravity, model.hover_fraction,
                        math.radians(backend.param("OFFB_MAX_TILT")),
                        (backend.param("THR_MAX") - 1000.0) / 1000.0)
    ctrl = controllers.build(cfg.controller, model)
    fb = FEEDBACK[cfg.feedback](np.random.default_rng(cfg.seed + 1_000_003))

    t_us = 0
    esc = (1000, 1000, 1000, 1000)
    log = LabLog()
    solve: list[float] = []
    sat = 0
    n_sp = 0
    next_hb = 0.0
    next_ctrl = 3.3
    period = 1.0 / ctrl.rate_hz

    def tick() -> tuple[float, list[float]]:
        nonlocal t_us, esc
        plant.advance(esc, PLANT_STEPS_PER_TICK)
        t_us += TICK_US
        mpu, mag, adc = plant.sensor_bytes(mag=(t_us % 12_000) == 0)
        link.before_tick()
        esc = backend.tick(t_us, mpu, mag, adc, STICKS)
        link.after_tick()
        t, st = t_us * 1e-6, plant.state
        fb.observe(t, st)
        return t, st

    def run_until(t_end: float) -> None:
        while t_us * 1e-6 < t_end - 1e-9:
            tick()

    # Boot and calibration on the ground, then arm and enter offboard as a ground station does.
    run_until(3.0)
    link.heartbeat()
    link.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    run_until(3.3)
    a = link.ack(mav.MAV_CMD_COMPONENT_ARM_DISARM)
    if a is None or a.result != mav.MAV_RESULT_ACCEPTED:
        raise LabError(f"arming refused: {_texts(link)}")
    link.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, OFFBOARD_MODE)
    t_off = 3.3
    start = np.array(plant.state[0:3])
    # Take-off: straight up to the start altitude, then across to the start point.
    above = np.array([start[0], start[1], traj.start.p[2]])
    climb = trajectory.min_jerk(start, above, TAKEOFF_S)
    across_s = max(3.0, 1.2 * float(np.linalg.norm(traj.start.p - above)))
    across = trajectory.min_jerk(above, traj.start.p, across_s)
    t_across = t_off + TAKEOFF_S
    t_traj0 = t_across + across_s + SETTLE_S
    t_traj1 = t_traj0 + traj.duration
    end_p = traj.sample(traj.duration).p
    land_p = np.array([end_p[0], end_p[1], start[2] + 0.3])  # aim below the ground: touch down
    land_s = max(4.0, 1.9 * float(abs(end_p[2] - start[2])))
    descend = trajectory.min_jerk(end_p, land_p, land_s)
    t_land1 = t_traj1 + land_s + 3.0
    total = t_land1
    wall0 = time.perf_counter()
    touchdown: float | None = None
    phase = "takeoff"
    next_progress = 1.0
    while True:
        t, st = tick()
        if t >= next_hb:
            link.heartbeat()
            next_hb += 1.0
        if t < t_across:
            phase, ref = "takeoff", climb(t - t_off)
        elif t < t_traj0:
            phase, ref = "takeoff", across(t - t_across)
        elif t < t_traj1:
            phase, ref = "track", traj.sample(t - t_traj0)
        else:
            phase, ref = "land", descend(t - t_traj1)
        if t + 1e-9 >= next_ctrl:
            next_ctrl += period
            c0 = time.perf_counter()
            sp = ctrl.update(fb.state(t), ref, period)
            solve.append(time.perf_counter() - c0)
            fb.command(np.array(sp.accel))
            if touchdown is not None:
                sp = sp.__class__(sp.q, 0.0, sp.roll, sp.pitch, sp.yaw, sp.saturated)
            link.setpoint(int(t * 1000), sp.q, sp.thrust)
            n_sp += 1
            sat += sp.saturated and phase == "track"
        log.t.append(t)
        log.ref.append(ref.p)
        log.pos.append(np.array(st[0:3]))
        log.tilt.append(math.degrees(math.acos(max(-1.0, min(1.0, math.cos(st[6]) *
                                                              math.cos(st[7]))))))
        log.phase.append(phase)
        if phase == "land" and touchdown is None and plant.on_ground:
            touchdown = t
            link.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
        if plant.crashed or t >= t_land1:
            break
        if progress is not None and t >= next_progress:
            progress(t, total)
            next_progress += 1.0
    wall = time.perf_counter() - wall0
    return _report(cfg, traj, log, solve, sat, n_sp, t_traj0, plant, backend, touchdown,
                   wall, ctrl.rate_hz), log


def _texts(link: LabLink) -> str:
    t = [m.text for m in link.received if m.get_type() == "STATUSTEXT"]
    return "; ".join(t[-3:]) or "no reason given"


def _report(cfg: LabConfig, traj: trajectory.Trajectory, log: LabLog, solve: list[float],
            sat: int, n_sp: int, t0: float, plant: Quadrotor, backend: SilBackend,
            touchdown: float | None, wall: float, rate: float) -> dict[str, object]:
    t = np.array(log.t)
    w0, w1 = t0 + traj.rms_window[0], t0 + traj.rms_window[1]
    sel = (t >= w0) & (t <= w1)
    err = np.array(log.ref)[sel] - np.array(log.pos)[sel]
    rms_axis = np.sqrt(np.mean(err**2, axis=0)) if len(err) else np.full(3, math.nan)
    norm = np.linalg.norm(err, axis=1) if len(err) else np.array([math.nan])
    s_ms = np.array(solve) * 1e3
    n_track = max(1, round(traj.duration * rate))
    sim = float(t[-1]) if len(t) else 0.0
    return {
        "trajectory": cfg.trajectory, "controller": cfg.controller, "preset": cfg.preset,
        "wind": cfg.wind, "feedback": cfg.feedback, "seed": cfg.seed, "backend": "sil",
        "rms_window_s": list(traj.rms_window),
        "position_rms_m": {"total": float(np.sqrt(np.mean(norm**2))),
                           "x": float(rms_axis[0]), "y": float(rms_axis[1]),
                           "z": float(rms_axis[2])},
        "position_max_m": float(np.max(norm)),
        "attitude_peak_deg": float(np.max(np.array(log.tilt)[sel])) if sel.any() else math.nan,
        "thrust_saturation_pct": 100.0 * sat / n_track,
        "solve_ms": {"mean": float(s_ms.mean()), "p95": float(np.percentile(s_ms, 95)),
                     "max": float(s_ms.max())},
        "setpoint_rate_hz": n_sp / max(sim - 3.3, 1e-9),
        "crashed": bool(plant.crashed),
        "touchdown_s": touchdown,
        "armed_at_end": bool(backend.sample().armed),
        "sim_seconds": sim, "wall_seconds": wall,
        "realtime_factor": sim / wall if wall > 0 else math.inf,
    }
