"""The thesis lab: controllers fly the firmware (SIL) over MAVLink; generators and estimators."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from megafc._fc import lib
from megafc.lab import controllers, trajectory
from megafc.lab.controllers.base import ThrustModel, setpoint_from_accel
from megafc.lab.controllers.mpc import have_osqp
from megafc.lab.feedback import Mocap
from megafc.lab.link import OFFBOARD_MODE, LabLink, mav
from megafc.lab.runner import LabConfig, fly
from megafc.plant import SensorConfig, get_preset
from megafc.scenario.runner import prepare_backend
from megafc.sil.backend import SilBackend


def _num_derivative(f, t: float, h: float = 1e-4) -> np.ndarray:
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("name", ["helix", "lissajous"])
def test_trajectory_derivatives_match_positions(name: str) -> None:
    tr = trajectory.build(name)
    for t in (0.5, 3.0, 7.7, 12.0):
        r = tr.sample(t)
        assert np.allclose(_num_derivative(lambda s: tr.sample(s).p, t), r.v, atol=1e-5)
        assert np.allclose(_num_derivative(lambda s: tr.sample(s).v, t), r.a, atol=1e-5)
        assert np.allclose(_num_derivative(lambda s: tr.sample(s).a, t), r.j, atol=1e-5)


def test_helix_is_the_thesis_closed_form() -> None:
    tr = trajectory.helix(base_alt=1.0)
    t = 4.5
    r = tr.sample(t)
    assert r.p == pytest.approx([5 * math.cos(math.pi * t / 9), 5 * math.sin(math.pi * t / 9),
                                 -(1.0 + t)])  # NED: z up is -z


def test_min_jerk_rests_at_both_ends() -> None:
    p0, p1 = np.array([0.0, 0.0, 0.0]), np.array([2.0, -1.0, -3.0])
    f = trajectory.min_jerk(p0, p1, 4.0)
    assert f(0.0).p == pytest.approx(p0)
    assert f(4.0).p == pytest.approx(p1)
    for t in (0.0, 4.0):
        assert f(t).v == pytest.approx(np.zeros(3), abs=1e-12)
        assert f(t).a == pytest.approx(np.zeros(3), abs=1e-12)
    assert f(2.0).p == pytest.approx((p0 + p1) / 2)  # symmetric: half way at half time
    # The peak speed of a minimum-jerk move is 15/8 of the mean speed.
    assert np.linalg.norm(f(2.0).v) == pytest.approx(15 / 8 * np.linalg.norm(p1 - p0) / 4.0)


def test_setpoint_from_accel_signs() -> None:
    model = ThrustModel.of(get_preset("thesis"))
    hover = setpoint_from_accel(np.zeros(3), 0.0, model)
    assert hover.roll == pytest.approx(0.0) and hover.pitch == pytest.approx(0.0)
    assert hover.thrust == pytest.approx(model.hover_fraction)
    north = setpoint_from_accel(np.array([2.0, 0.0, 0.0]), 0.0, model)
    assert north.pitch < 0.0  # nose down to accelerate forward (FRD, ZYX)
    east = setpoint_from_accel(np.array([0.0, 2.0, 0.0]), 0.0, model)
    assert east.roll > 0.0  # right wing down to accelerate to the right
    up = setpoint_from_accel(np.array([0.0, 0.0, -2.0]), 0.0, model)
    assert up.thrust > model.hover_fraction
    steep = setpoint_from_accel(np.array([50.0, 0.0, 0.0]), 0.0, model)
    assert steep.saturated and abs(steep.pitch) == pytest.approx(model.max_tilt, abs=1e-6)


def _mocap_errors(with_command: bool) -> tuple[float, float]:
    tr = trajectory.helix()
    m = Mocap(np.random.default_rng(4))
    ev, ep = [], []
    for k in range(int(12 / 0.004)):
        t = k * 0.004
        r = tr.sample(t)
        if with_command:
            m.command(r.a)  # the controller's command, here exactly what the vehicle does
        m.observe(t, [*r.p, *r.v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        if t > 1.0:
            s = m.state(t)
            ev.append(s.v - r.v)
            ep.append(s.p - r.p)
    return float(np.sqrt(np.mean(np.square(ep)))), float(np.sqrt(np.mean(np.square(ev))))


def test_mocap_estimate_on_a_known_stream() -> None:
    p_rms, v_rms = _mocap_errors(with_command=True)
    assert p_rms < 1.5e-3  # the 10 ms latency is predicted away; noise 1 mm
    assert v_rms < 0.04
    # Differencing the raw 1 mm samples at 100 Hz would give sqrt(2) * 1 mm / 10 ms = 14 cm/s.
    assert v_rms < 0.3 * math.sqrt(2) * 1e-3 / 0.01
    _, v_blind = _mocap_errors(with_command=False)
    assert v_rms < v_blind  # the commanded acceleration is information


# Without OSQP (CI installs only the test extra) the mpc flies on the built-in box-QP solver.
SOLVER = "osqp" if have_osqp() else "numpy"


@pytest.mark.parametrize("ctrl", controllers.NAMES)
def test_controller_holds_a_hover(ctrl: str) -> None:
    rep, _ = fly(LabConfig("hover", ctrl, wind="none", feedback="truth", seed=2,
                           mpc_solver=SOLVER))
    assert not rep["crashed"]
    assert rep["position_rms_m"]["total"] < 0.01, rep["position_rms_m"]
    assert rep["touchdown_s"] is not None and not rep["armed_at_end"]


@pytest.mark.parametrize("ctrl", controllers.NAMES)
def test_controller_tracks_a_line(ctrl: str) -> None:
    rep, log = fly(LabConfig("line", ctrl, wind="none", feedback="truth", seed=3,
                             mpc_solver=SOLVER))
    assert not rep["crashed"]
    assert rep["position_rms_m"]["total"] < 0.03, rep["position_rms_m"]
    track = [p for p, ph in zip(log.pos, log.phase, strict=True) if ph == "track"]
    assert track[-1][0] - track[0][0] == pytest.approx(4.0, abs=0.1)  # it really went along x


def test_best_controller_on_the_helix_in_default_gusts() -> None:
    rep, _ = fly(LabConfig("helix", "lqr", wind="thesis", feedback="mocap", seed=1))
    assert rep["position_rms_m"]["total"] < 0.015
    assert rep["setpoint_rate_hz"] > 90  # 100 Hz controller, every setpoint on the wire


def test_firmware_takes_back_when_setpoints_stop() -> None:
    vehicle = get_preset("thesis")
    backend = SilBackend()
    prepare_backend(backend, "mpu9250", SensorConfig(), vehicle.frame, {})
    link = LabLink(backend)
    # 1 g on z, still, with one count of noise: identical bytes every read are a frozen IMU
    still = [bytes(4) + (4096 + k).to_bytes(2, "big", signed=True) + bytes(8) for k in (0, 1)]
    t_us = 0

    def run(seconds: float, setpoints: bool) -> None:
        nonlocal t_us
        for _ in range(round(seconds / 0.004)):
            t_us += 4000
            if setpoints and t_us % 20_000 == 0:
                link.setpoint(t_us // 1000, (1.0, 0.0, 0.0, 0.0), 0.2)
            link.before_tick()
            backend.tick(t_us, still[(t_us // 4000) % 2], None, 0, (1500, 1500, 1000, 1500))
            link.after_tick()

    run(3.0, False)
    link.heartbeat()
    link.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    run(0.3, False)
    assert link.ack(mav.MAV_CMD_COMPONENT_ARM_DISARM).result == mav.MAV_RESULT_ACCEPTED
    link.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, OFFBOARD_MODE)
    run(0.3, True)
    assert link.ack(mav.MAV_CMD_DO_SET_MODE).result == mav.MAV_RESULT_ACCEPTED
    fw = backend.fw
    assert fw is not None
    run(1.0, True)
    assert fw.state.mode == lib.FC_MODE_OFFBOARD and fw.state.offb.accepted >= 40
    run(0.7, False)  # OFFB_TIMEOUT 0.5 s without a setpoint
    assert fw.state.mode == lib.FC_MODE_STABILIZE


def test_cli_single_run_and_bad_arguments(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    r = subprocess.run([sys.executable, "-m", "megafc", "lab", "--trajectory", "hover",
                        "--controller", "pid", "--wind", "none", "--report", str(out),
                        "--json"], check=False, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert rep["controller"] == "pid" and rep["trajectory"] == "hover"
    for key in ("position_rms_m", "position_max_m", "attitude_peak_deg",
                "thrust_saturation_pct", "solve_ms", "setpoint_rate_hz"):
        assert key in rep
    bad = subprocess.run([sys.executable, "-m", "megafc", "lab", "--controller", "nope"],
                         check=False, capture_output=True, text=True)
    assert bad.returncode == 2
    missing = subprocess.run([sys.executable, "-m", "megafc", "lab", "--report",
                              str(tmp_path / "no" / "r.json")], check=False,
                             capture_output=True, text=True)
    assert missing.returncode == 2 and "does not exist" in missing.stderr
