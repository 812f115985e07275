"""The lab's attitude observers on a sensor stream with known truth, and `--estimators` and the
gps-ekf feedback on a flight."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from megafc.lab import estimators as est
from megafc.lab.runner import LabConfig, fly
from megafc.plant import sensors as S


def _truth(t: float) -> tuple[float, float, float]:
    a = 0.0 if t < 3 else (1.0 if t > 6 else math.sin((t - 3) / 3 * math.pi / 2) ** 2)
    return (a * 0.3 * math.sin(1.1 * t), a * 0.25 * math.sin(0.7 * t + 1),
            a * 0.8 * math.sin(0.3 * t) + 0.5)


def _stream(seconds: float = 30.0, gyro_bias_dps: tuple[float, float, float] = (0.6, -0.4, 0.3)
            ) -> est.Record:
    """Registers as the plant's sensor models make them (noise, bias, iron, quantisation) for a
    vehicle that turns without accelerating; truth is the attitude that made them."""
    cfg = S.SensorConfig(imu=S.ImuConfig(gyro_bias_dps=gyro_bias_dps))
    rng = np.random.default_rng(1)
    dt, h = 0.004, 1e-5
    rec = est.Record([], [], [], [])
    for k in range(int(seconds / dt)):
        t = k * dt
        r, p, y = _truth(t)
        d = [(b - a) / (2 * h) for a, b in zip(_truth(t - h), _truth(t + h), strict=True)]
        rates = (d[0] - math.sin(p) * d[2],
                 math.cos(r) * d[1] + math.sin(r) * math.cos(p) * d[2],
                 -math.sin(r) * d[1] + math.cos(r) * math.cos(p) * d[2])
        rot = est.rotation(est.euler_to_quat(r, p, y))
        mpu = S.mpu_registers(rot.T @ np.array([0.0, 0.0, -S.GRAVITY]), rates, cfg.imu,
                              rng.normal(size=7))
        field = rot.T @ np.array(S.earth_field_ned(cfg.mag))
        mag = S.ak8963_registers(field, cfg.mag, rng.normal(size=3)) if k % 3 == 0 else None
        rec.imu.append(est.decode(t, mpu, mag, cfg.mag))
        rec.truth.append((r, p, y))
        rec.firmware.append((r, p, y))  # no firmware in this stream
        rec.airborne.append(t > 8.0)
    return rec


def test_decode_inverts_the_register_models() -> None:
    cfg = S.SensorConfig.ideal()
    f, w = (1.0, -2.0, -9.0), (0.1, -0.2, 0.3)
    mpu = S.mpu_registers(f, w, cfg.imu, [0.0] * 7)
    field = (20.0, -5.0, 40.0)
    s = est.decode(0.0, mpu, S.ak8963_registers(field, S.SensorConfig().mag, [0.0] * 3),
                   S.SensorConfig().mag)
    assert s.acc == pytest.approx(f, abs=S.GRAVITY / S.ACCEL_LSB_PER_G)
    assert s.gyro == pytest.approx(w, abs=math.radians(1 / S.GYRO_LSB_PER_DPS))
    assert s.mag == pytest.approx(field, abs=0.3)  # hard and soft iron taken out


def test_observers_on_a_known_stream() -> None:
    errors = est.compare(_stream(), rest_s=2.0)
    for name in ("madgwick", "madgwick+ekf"):
        e = errors[name]
        assert e["roll"] < 0.5 and e["pitch"] < 0.5 and e["yaw"] < 1.0, (name, e)
    # Without the boot-time bias removal and the filters' corrections, the gyro alone drifts.
    rec = _stream(seconds=30.0)
    q = est.euler_to_quat(*rec.truth[0])
    drift = []
    for a, b in zip(rec.imu, rec.imu[1:], strict=False):
        q = q + 0.5 * est.quat_mul(q, np.array([0.0, *a.gyro])) * (b.t - a.t)
        q /= np.linalg.norm(q)
        drift.append(est.quat_to_euler(q))
    gyro_only = est.mean_abs_errors_deg(drift[2000:], rec.truth[2001:])
    assert gyro_only["yaw"] > 3 * errors["madgwick"]["yaw"]


def test_estimators_command_on_a_flight() -> None:
    r = subprocess.run([sys.executable, "-m", "megafc", "lab", "--estimators", "--trajectory",
                        "hover", "--controller", "pid", "--json"], capture_output=True,
                       text=True, timeout=300, check=False)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    errors = doc["mean_abs_error_deg"]
    assert set(errors) == {"complementary (firmware)", "madgwick", "madgwick+ekf"}
    for e in errors.values():
        assert 0.0 < e["roll"] < 2.0 and 0.0 < e["pitch"] < 2.0 and e["yaw"] < 5.0, errors
    assert doc["airborne_s"] > 10.0


def test_gps_ekf_feedback_flies_a_hover_within_the_gps_error() -> None:
    rep, _ = fly(LabConfig("hover", "pid", wind="thesis", feedback="gps-ekf", seed=4))
    assert not rep["crashed"] and rep["touchdown_s"] is not None
    # A NEO-6M's wander (0.7 m horizontal, 1.2 m vertical) bounds what any filter can do: the
    # vehicle follows the fused estimate, so its true error is of that size, not centimetres.
    assert 0.05 < rep["position_rms_m"]["total"] < 2.0
