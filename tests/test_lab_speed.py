"""The lab's hot paths, written in plain floats for speed, against their matrix forms; and the
real-time figures every in-process report carries."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from megafc.lab import estimators
from megafc.lab.controllers.base import ThrustModel, setpoint_from_accel
from megafc.lab.feedback import ImuStream, Mocap
from megafc.lab.runner import LabConfig, fly
from megafc.lab.vehicle import RawSensors
from megafc.plant import get_preset
from megafc.plant.sensors import ACCEL_LSB_PER_G, GRAVITY, MagConfig


def _matrix_setpoint(acc: np.ndarray, yaw: float, model: ThrustModel
                     ) -> tuple[float, float, float, float, np.ndarray]:
    """The same map with vectors: f = m (a - g e3), tilt clipped, b3 = -f / |f|."""
    m, g = model.mass, model.gravity
    f = m * (acc - np.array([0.0, 0.0, g]))
    f[2] = min(f[2], -0.1 * m * g)
    h = math.hypot(f[0], f[1])
    lim = -f[2] * math.tan(model.max_tilt)
    if h > lim:
        f[:2] *= lim / h
    t_max = model.max_thrust()
    if np.linalg.norm(f) > t_max:  # past THR_MAX: keep the vertical, shorten the horizontal
        f[2] = max(f[2], -t_max)
        f[:2] *= math.sqrt(max(t_max**2 - f[2] ** 2, 0.0)) / math.hypot(f[0], f[1])
    b3 = -f / np.linalg.norm(f)
    b2 = np.cross(b3, [math.cos(yaw), math.sin(yaw), 0.0])
    b2 /= np.linalg.norm(b2)
    b1 = np.cross(b2, b3)
    return (math.atan2(b2[2], b3[2]), -math.asin(b1[2]), math.atan2(b1[1], b1[0]),
            min(model.fraction(float(np.linalg.norm(f))), model.max_fraction),
            f / m + np.array([0.0, 0.0, g]))


def test_setpoint_map_equals_its_matrix_form() -> None:
    model = ThrustModel.of(get_preset("thesis"))
    rng = np.random.default_rng(3)
    clipped = 0
    for _ in range(300):
        acc = rng.normal(0.0, 6.0, 3)
        yaw = float(rng.uniform(-math.pi, math.pi))
        sp = setpoint_from_accel(acc, yaw, model)
        roll, pitch, yaw_out, frac, a_out = _matrix_setpoint(acc, yaw, model)
        assert abs(sp.roll - roll) < 1e-12 and abs(sp.pitch - pitch) < 1e-12
        assert abs(math.remainder(sp.yaw - yaw_out, 2 * math.pi)) < 1e-12
        assert abs(sp.thrust - frac) < 1e-12
        assert np.allclose(sp.accel, a_out, atol=1e-12)
        clipped += sp.saturated
    assert 30 < clipped < 270  # both branches were exercised


def test_mocap_filter_equals_its_matrix_form() -> None:
    fb = Mocap(np.random.default_rng(1))
    rng = np.random.default_rng(2)
    x = np.zeros((3, 2))
    p = np.tile(np.eye(2), (3, 1, 1))
    t = 0.0
    fb.measure(t, np.zeros(3), np.zeros(3))
    for _ in range(200):
        dt = float(rng.choice([0.008, 0.012]))
        t += dt
        u = rng.normal(0.0, 2.0, 3)
        z = rng.normal(0.0, 0.1, 3)
        fb.command(u)
        fb.measure(t, z, np.zeros(3))
        f = np.array([[1.0, dt], [0.0, 1.0]])
        b = np.array([dt * dt / 2, dt])
        q = fb.q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        for i in range(3):
            xi = f @ x[i] + b * u[i]
            pi = f @ p[i] @ f.T + q
            k = pi[:, 0] / (pi[0, 0] + fb.pos_sigma**2)
            x[i] = xi + k * (z[i] - xi[0])
            p[i] = pi - np.outer(k, pi[0, :])
    assert np.allclose(fb._x, x, atol=1e-12) and np.allclose(fb._P, p, atol=1e-15)


def test_imu_stream_equals_decode_calibrate_rotate() -> None:
    """The telemetry acceleration: the decoded, level-trimmed specific force rotated by the
    firmware's attitude, plus gravity, averaged per 20 ms and delivered one period late."""
    rng = np.random.default_rng(5)
    stream = ImuStream()
    cal = estimators.Calibrated(stream.rest_s)
    acc_sum, n, delivered = np.zeros(3), 0, []
    expect: list[np.ndarray] = []
    for k in range(1, 1200):
        t = 0.004 * k
        counts = np.round(rng.normal([0.0, 0.0, ACCEL_LSB_PER_G], 300.0)).astype(int)
        mpu = b"".join(int(c).to_bytes(2, "big", signed=True) for c in counts) + bytes(8)
        att = SimpleNamespace(roll=rng.normal(0, 0.3), pitch=rng.normal(0, 0.3),
                              yaw=rng.uniform(-3, 3))
        veh = SimpleNamespace(raw=RawSensors(t, mpu, None), firmware=lambda a=att: a)
        stream.observe(t, veh)
        imu = cal.feed(estimators.decode(t, mpu, None, MagConfig()))
        if imu is not None:
            rot = estimators.rotation(estimators.euler_to_quat(att.roll, att.pitch, att.yaw))
            acc_sum += rot @ imu.acc + np.array([0.0, 0.0, GRAVITY])
            n += 1
        if k % 5 == 0:  # every 20 ms (the stream's own period boundaries)
            if n:
                expect.append(acc_sum / n)
            acc_sum, n = np.zeros(3), 0
        if stream.latest is not None and (not delivered or
                                          stream.latest[1] != delivered[-1][1]):
            delivered.append(stream.latest)
    assert len(delivered) > 100
    # the stream's windows end on its own clock; match each delivery to the window it averaged
    got = np.array([a for a, _ in delivered])
    want = np.array(expect[len(expect) - len(got) - 1:-1])
    assert np.allclose(got, want, atol=1e-9)


def test_report_carries_real_time_against_the_lockstep() -> None:
    rep, _ = fly(LabConfig("hover", "pid", wind="none", seed=1))
    assert rep["realtime_factor"] > 0
    share = rep["lab_over_lockstep"]
    assert share is not None and 0.0 < share < 1.0
    # the whole flight is never faster than the lockstep inside it
    assert rep["lockstep_realtime_factor"] > rep["realtime_factor"]
