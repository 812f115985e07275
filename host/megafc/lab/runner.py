"""One lab flight: a controller flying the firmware over MAVLink, from take-off to disarm.

The runner owns everything that is not the controller's: boot and calibration, arming by a
ground-station command (the receiver sits on the pins, sticks centred, throttle low, as on a
field), the switch to offboard, the take-off to the trajectory's start (a minimum-jerk climb
flown by the same controller), the trajectory, the landing and the disarm. The controller only
turns feedback and a reference into a setpoint, at its own rate.

The vehicle is the in-process SIL (`lab.vehicle.LocalVehicle`: plant and firmware in the
scenario lockstep) or, with `connect`, a MAVLink server (`lab.remote.RemoteVehicle`: `megafc sil
--serve`, `megafc hil --serve`); the flight script is the same for both.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from megafc.lab import controllers, estimators, trajectory
from megafc.lab.controllers.base import ThrustModel
from megafc.lab.feedback import make_feedback
from megafc.lab.link import OFFBOARD_MODE, mav
from megafc.lab.vehicle import WINDS, LocalVehicle, RawSensors, tilt_deg
from megafc.plant import get_preset

TAKEOFF_S = 4.0
SETTLE_S = 1.5
RAMP_S = 2.0  # s: a moving trajectory's speed ramps up from rest over this
BOOT_S = 3.0  # the firmware's boot and gyro calibration on the ground
ProgressFn = Callable[[float, float], None]
__all__ = ["WINDS", "LabConfig", "LabError", "LabLog", "fly"]


@dataclass
class LabConfig:
    trajectory: str = "helix"
    controller: str = "pid"
    preset: str = "thesis"
    wind: str = "thesis"
    feedback: str = "mocap"
    seed: int = 1
    connect: str | None = None  # a MAVLink server's URL instead of the in-process SIL
    mpc_solver: str = "osqp"
    record_imu: bool = False  # keep the sensor stream for the estimators (in-process only)


@dataclass
class LabLog:
    t: list[float] = field(default_factory=list)
    ref: list[np.ndarray] = field(default_factory=list)
    pos: list[np.ndarray] = field(default_factory=list)
    tilt: list[float] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)
    tau: list[float] = field(default_factory=list)  # trajectory time in the track phase
    imu: estimators.Record | None = None  # with LabConfig.record_imu


class LabError(RuntimeError):
    """The firmware refused a step the runner needs (arming, offboard), or the link failed."""


class Link(Protocol):
    def setpoint(self, time_boot_ms: int, q: tuple[float, float, float, float],
                 thrust: float) -> None: ...

    def heartbeat(self) -> None: ...

    def command(self, cmd: int, *params: float) -> None: ...

    def ack(self, cmd: int) -> Any | None: ...

    def texts(self) -> list[str]: ...


class Vehicle(Protocol):
    """What the flight needs of a vehicle, in-process or over a link."""

    backend_name: str

    @property
    def link(self) -> Link: ...

    @property
    def t(self) -> float: ...

    def step(self) -> float: ...

    def run_until(self, t_end: float) -> None: ...

    @property
    def raw(self) -> RawSensors | None: ...

    def truth(self) -> Sequence[float]: ...

    def armed(self) -> bool: ...

    def firmware(self) -> Any: ...

    @property
    def on_ground(self) -> bool: ...

    @property
    def contact_time(self) -> float | None: ...

    @property
    def crashed(self) -> bool: ...

    def param(self, name: str) -> float: ...

    def close(self) -> None: ...


def open_vehicle(cfg: LabConfig) -> Vehicle:
    if cfg.connect is not None:
        from megafc.lab.remote import RemoteVehicle

        return RemoteVehicle(cfg.connect)
    return LocalVehicle(cfg.preset, cfg.wind, cfg.seed, mag_calibrated=cfg.record_imu)


def fly(cfg: LabConfig, progress: ProgressFn | None = None) -> tuple[dict[str, object], LabLog]:
    traj = trajectory.build(cfg.trajectory, np.random.default_rng(cfg.seed + 2_000_003))
    veh = open_vehicle(cfg)
    try:
        return _fly(cfg, traj, veh, progress)
    finally:
        veh.close()


def _fly(cfg: LabConfig, traj: trajectory.Trajectory, veh: Vehicle,
         progress: ProgressFn | None) -> tuple[dict[str, object], LabLog]:
    vehicle = get_preset(cfg.preset)
    base = ThrustModel.of(vehicle, veh.param("BAT_V_REF"))
    model = ThrustModel(base.mass, base.gravity, base.hover_fraction,
                        math.radians(veh.param("OFFB_MAX_TILT")),
                        (veh.param("THR_MAX") - 1000.0) / 1000.0)
    ctrl = controllers.build(cfg.controller, model, mpc_solver=cfg.mpc_solver)
    fb = make_feedback(cfg.feedback, np.random.default_rng(cfg.seed + 1_000_003),
                       remote=cfg.connect is not None)
    link = veh.link
    log = LabLog()
    solve: list[float] = []
    sat = 0
    n_sp = 0
    period = 1.0 / ctrl.rate_hz

    rec = estimators.Record([], [], [], []) if cfg.record_imu else None
    mag_cfg = getattr(veh, "sensor_config", None)

    def tick() -> tuple[float, Sequence[float]]:
        t = veh.step()
        st = veh.truth()
        fb.observe(t, st, veh)
        raw = veh.raw
        if rec is not None and raw is not None and mag_cfg is not None:
            rec.imu.append(estimators.decode(raw.t, raw.mpu, raw.mag, mag_cfg.mag))
            rec.truth.append((st[6], st[7], st[8]))
            fw = veh.firmware()
            rec.firmware.append((fw.roll, fw.pitch, fw.yaw))
            rec.airborne.append(not veh.on_ground)
        return t, st

    # Boot and calibration on the ground, then arm and enter offboard as a ground station does.
    t_boot = veh.t
    while veh.t < t_boot + BOOT_S - 1e-9:
        tick()
    link.heartbeat()
    link.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    _wait_ack(veh, tick, mav.MAV_CMD_COMPONENT_ARM_DISARM, "arming")
    link.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, OFFBOARD_MODE)
    t_off = veh.t
    next_hb = t_off
    next_ctrl = t_off
    start = np.array(veh.truth()[0:3])
    # Take-off: straight up to the start altitude, then across to the start point.
    above = np.array([start[0], start[1], traj.start.p[2]])
    climb = trajectory.min_jerk(start, above, TAKEOFF_S)
    across_s = max(3.0, 1.2 * float(np.linalg.norm(traj.start.p - above)))
    across = trajectory.min_jerk(above, traj.start.p, across_s)
    t_across = t_off + TAKEOFF_S
    t_traj0 = t_across + across_s + SETTLE_S
    # A trajectory that starts moving (the helix at 1.9 m/s) is entered through a smooth
    # time warp from rest instead of a step in the reference's velocity, which would kick
    # every controller into its limits at the start.
    warp = trajectory.Warp(RAMP_S if float(np.linalg.norm(traj.start.v)) > 1e-6 else 0.0)
    t_traj1 = t_traj0 + traj.duration + warp.delay
    end_p = traj.sample(traj.duration).p if traj.pad is None else start
    land_p = np.array([end_p[0], end_p[1], start[2] + 0.3])  # aim below the ground: touch down
    land_s = max(4.0, 1.9 * float(abs(end_p[2] - start[2])))
    descend = trajectory.min_jerk(end_p, land_p, land_s)
    t_end = t_traj1 + (land_s + 3.0 if traj.pad is None else 3.0)
    wall0 = time.perf_counter()
    lock0 = getattr(veh, "lockstep_wall", None)
    touchdown: float | None = None
    pad_result: dict[str, object] | None = None
    last_air: Sequence[float] = veh.truth()
    next_disarm = 0.0
    phase = "takeoff"
    tau = -1.0
    next_progress = t_off + 1.0
    while True:
        t, st = tick()
        if t >= next_hb:
            link.heartbeat()
            next_hb += 1.0
        if t < t_across:
            phase, ref = "takeoff", climb(t - t_off)
        elif t < t_traj0:
            phase, ref = "takeoff", across(t - t_across)
        elif t < t_traj1 and touchdown is None:
            tau = warp.tau(t - t_traj0)
            phase, ref = "track", warp.ref(traj, t - t_traj0)
        else:
            phase, ref = "land", descend(t - t_traj1)
        if t + 1e-9 >= next_ctrl:
            next_ctrl += period
            if next_ctrl < t:  # a remote vehicle's clock may jump: do not catch up in a burst
                next_ctrl = t + period
            c0 = time.perf_counter()
            sp = ctrl.update(fb.state(t), ref, period)
            solve.append(time.perf_counter() - c0)
            fb.command(np.array(sp.accel))
            if touchdown is not None:
                sp = sp.__class__(sp.q, 0.0, sp.roll, sp.pitch, sp.yaw, sp.saturated)
            link.setpoint(int(t * 1000) & 0xFFFFFFFF, sp.q, sp.thrust)
            n_sp += 1
            sat += sp.saturated and phase == "track"
        log.t.append(t)
        log.ref.append(ref.p)
        log.pos.append(np.array(st[0:3]))
        log.tilt.append(tilt_deg(st))
        log.phase.append(phase)
        log.tau.append(tau if phase == "track" else -1.0)
        contact = veh.contact_time
        if phase in ("track", "land") and touchdown is None and contact is not None and \
                contact > t_across:
            touchdown = next_disarm = t
            if traj.pad is not None:
                pad_result = _touchdown(traj.pad, tau, last_air, phase)
                t_end = t + 3.0
        if not veh.on_ground:
            last_air = st
        if touchdown is not None and t >= next_disarm and veh.armed():
            # The firmware refuses a DISARM until its land detector agrees (LAND_TIME after
            # the thrust went down): ask again, as a ground station's user would.
            link.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
            next_disarm = t + 0.25
        if veh.crashed or t >= t_end:
            break
        if progress is not None and t >= next_progress:
            progress(t - t_boot, t_end - t_boot)
            next_progress += 1.0
    wall = time.perf_counter() - wall0
    lock_wall = None if lock0 is None else float(getattr(veh, "lockstep_wall", lock0)) - lock0
    rep = _report(cfg, traj, log, solve, sat, n_sp, t_traj0, veh, touchdown, wall, ctrl.rate_hz,
                  t_off, lock_wall)
    if traj.pad is not None:
        rep["landing"] = pad_result or {"success": False, "reason": "no touchdown"}
    log.imu = rec
    return rep, log


def _wait_ack(veh: Vehicle, step: Callable[[], object], cmd: int, what: str,
              timeout: float = 1.5) -> None:
    t_end = veh.t + timeout
    while veh.t < t_end:
        step()
        a = veh.link.ack(cmd)
        if a is not None:
            if a.result != mav.MAV_RESULT_ACCEPTED:
                break
            return
    raise LabError(f"{what} refused: {'; '.join(veh.link.texts()[-3:]) or 'no answer'}")


def _touchdown(pad: trajectory.Pad, t: float, st: Sequence[float], phase: str
               ) -> dict[str, object]:
    """The landing's outcome against the pad at contact: the thesis's success is a touchdown
    within 10 cm of its centre at <= 0.5 m/s relative speed."""
    miss = float(np.linalg.norm(np.array(st[0:2]) - pad.position(t)[:2]))
    rel = float(np.linalg.norm(np.array(st[3:6]) - pad.velocity(t)))
    ok = miss <= 0.10 and rel <= 0.5 and phase == "track"
    return {"success": ok, "miss_m": miss, "relative_speed_m_s": rel,
            "touchdown_s": t, "reason": "" if ok else
            ("missed the pad" if miss > 0.10 else "too fast" if rel > 0.5 else "late")}


def _report(cfg: LabConfig, traj: trajectory.Trajectory, log: LabLog, solve: list[float],
            sat: int, n_sp: int, t0: float, veh: Vehicle, touchdown: float | None, wall: float,
            rate: float, t_off: float, lock_wall: float | None) -> dict[str, object]:
    t = np.array(log.t)
    tau = np.array(log.tau)
    track = np.array([ph == "track" for ph in log.phase], bool)
    sel = (tau >= traj.rms_window[0]) & (tau <= traj.rms_window[1]) & track
    err = np.array(log.ref)[sel] - np.array(log.pos)[sel]
    rms_axis = np.sqrt(np.mean(err**2, axis=0)) if len(err) else np.full(3, math.nan)
    norm = np.linalg.norm(err, axis=1) if len(err) else np.array([math.nan])
    s_ms = np.array(solve) * 1e3
    n_track = max(1, round(float(track.sum()) * (t[1] - t[0] if len(t) > 1 else 0.004) * rate))
    sim = float(t[-1] - t[0]) if len(t) else 0.0
    return {
        "trajectory": cfg.trajectory, "controller": cfg.controller,
        # over --connect the server's vehicle and wind fly, and its truth is the feedback
        "preset": cfg.preset if cfg.connect is None else "server",
        "wind": cfg.wind if cfg.connect is None else "server",
        "feedback": cfg.feedback if cfg.connect is None else "server truth",
        "seed": cfg.seed,
        "backend": veh.backend_name, "rms_window_s": list(traj.rms_window),
        "position_rms_m": {"total": float(np.sqrt(np.mean(norm**2))),
                           "x": float(rms_axis[0]), "y": float(rms_axis[1]),
                           "z": float(rms_axis[2])},
        "position_max_m": float(np.max(norm)),
        "attitude_peak_deg": float(np.max(np.array(log.tilt)[sel])) if sel.any() else math.nan,
        "thrust_saturation_pct": 100.0 * sat / n_track,
        "solve_ms": {"mean": float(s_ms.mean()), "p95": float(np.percentile(s_ms, 95)),
                     "max": float(s_ms.max())},
        "setpoint_rate_hz": n_sp / max(float(t[-1]) - t_off, 1e-9) if len(t) else 0.0,
        "crashed": bool(veh.crashed),
        "touchdown_s": touchdown,
        "armed_at_end": bool(veh.armed()),
        "sim_seconds": sim, "wall_seconds": wall,
        "realtime_factor": sim / wall if wall > 0 else math.inf,
        # The plant + firmware lockstep alone over the same flight (in-process only), and the
        # share of its speed the whole flight kept: the lab's own cost as a ratio.
        "lockstep_realtime_factor": (sim / lock_wall if lock_wall else None),
        "lab_over_lockstep": (lock_wall / wall if lock_wall and wall > 0 else None),
    }
