"""Attitude observers of the thesis (ch. 5.2): Madgwick, and Madgwick combined with an EKF.

Both run on the host, on the sensor registers the firmware read (`RawSensors`), decoded with
the chips' scales and axis maps. `compare` puts them next to the firmware's own complementary
filter (its estimate as it flew) on the same recorded stream and reports the mean absolute
roll/pitch/yaw errors, as the thesis's Table 5.2 does.

- `Madgwick`: the gradient-descent MARG filter (Madgwick 2010): the gyro quaternion rate minus
  beta times the normalised gradient of the accelerometer (gravity) and magnetometer (the
  Earth's field, its horizontal/vertical parts re-estimated each step) objectives.
- `MadgwickEkf`: the thesis's combination: an EKF on (quaternion, gyro bias) that propagates
  with the gyro and takes Madgwick's quaternion as its measurement. The EKF learns the gyro's
  residual bias from Madgwick's drift-free attitude and averages Madgwick's sensor noise.

Both take the gyro bias and the accelerometer's level trim from the first seconds at rest, as
the firmware's boot calibration does; the magnetometer arrives calibrated (see `decode`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from megafc.plant.sensors import (
    ACCEL_LSB_PER_G,
    GRAVITY,
    GYRO_LSB_PER_DPS,
    MAG_UT_PER_LSB,
    MagConfig,
    asa_factor,
)

Quat = np.ndarray


@dataclass(frozen=True)
class Imu:
    """One decoded sample, body FRD: gyro [rad/s], specific force [m/s^2], field [uT] or None."""

    t: float
    gyro: np.ndarray
    acc: np.ndarray
    mag: np.ndarray | None


def decode(t: float, mpu: bytes, mag: bytes | None, mag_cfg: MagConfig) -> Imu:
    """Registers -> body-frame physical units. The magnetometer is corrected with the iron
    model the plant applied (what a perfect `megafc magcal` would have found)."""
    ax, ay, az, _temp, gx, gy, gz = np.frombuffer(mpu[:14], ">i2").astype(float)
    k_acc = GRAVITY / ACCEL_LSB_PER_G
    k_gyr = math.radians(1.0 / GYRO_LSB_PER_DPS)
    acc = np.array([ax, -ay, -az]) * k_acc  # MPU FLU -> body FRD
    gyro = np.array([gx, -gy, -gz]) * k_gyr
    field = None
    if mag is not None:
        raw = np.frombuffer(mag[:6], "<i2").astype(float)
        sensed = raw * MAG_UT_PER_LSB * np.array([asa_factor(a) for a in mag_cfg.asa])
        m = np.linalg.solve(np.array(mag_cfg.soft_iron), sensed - np.array(mag_cfg.hard_iron_ut))
        field = np.array([m[1], -m[0], m[2]])  # AK8963 (-y_b, x_b, z_b) -> body FRD
    return Imu(t, gyro, acc, field)


def quat_mul(a: Quat, b: Quat) -> Quat:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def quat_to_euler(q: Quat) -> tuple[float, float, float]:
    """ZYX Euler angles of the body -> NED quaternion (w, x, y, z)."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def euler_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def rotation(q: Quat) -> np.ndarray:
    """Body -> NED rotation matrix of the unit quaternion."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def attitude_from(acc: np.ndarray, mag: np.ndarray | None) -> Quat:
    """Roll and pitch from gravity, yaw from the tilt-compensated field (0 without one)."""
    roll = math.atan2(-acc[1], -acc[2])
    pitch = math.atan2(acc[0], math.hypot(acc[1], acc[2]))
    yaw = 0.0
    if mag is not None:
        level = rotation(euler_to_quat(roll, pitch, 0.0)) @ mag
        yaw = math.atan2(-level[1], level[0])
    return euler_to_quat(roll, pitch, yaw)


class Calibrated:
    """Gyro bias and accelerometer level trim from the samples at rest (the first `rest_s`)."""

    def __init__(self, rest_s: float) -> None:
        self.rest_s = rest_s
        self._g: list[np.ndarray] = []
        self._a: list[np.ndarray] = []
        self.gyro_bias = np.zeros(3)
        self.acc_trim = np.zeros(3)
        self.ready = False

    def feed(self, s: Imu) -> Imu | None:
        if not self.ready:
            if s.t < self.rest_s:
                self._g.append(s.gyro)
                self._a.append(s.acc)
                return None
            self.gyro_bias = np.mean(self._g, axis=0) if self._g else np.zeros(3)
            mean_a = np.mean(self._a, axis=0) if self._a else np.array([0.0, 0.0, -GRAVITY])
            self.acc_trim = mean_a - np.array([0.0, 0.0, -GRAVITY])  # the board sits level
            self.ready = True
        return Imu(s.t, s.gyro - self.gyro_bias, s.acc - self.acc_trim, s.mag)


class Madgwick:
    name = "madgwick"

    def __init__(self, beta: float = 0.002) -> None:
        self.beta = beta
        self.q: Quat | None = None
        self.t = 0.0
        self.mag: np.ndarray | None = None

    def update(self, s: Imu) -> Quat:
        if s.mag is not None:
            self.mag = s.mag
        if self.q is None:
            q0 = attitude_from(s.acc, self.mag)
            if self.mag is not None:  # yaw from the first field sample (the firmware's way)
                self.q, self.t = q0, s.t
            return q0
        dt = s.t - self.t
        self.t = s.t
        q = self.q
        w, x, y, z = q
        qdot = 0.5 * quat_mul(q, np.array([0.0, *s.gyro]))
        na = float(np.linalg.norm(s.acc))
        if na > 1e-6:
            a = -s.acc / na  # the body-frame direction of NED "down" when not accelerating
            r2 = np.array([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
            f = r2 - a
            j = np.array([[-2 * y, 2 * z, -2 * w, 2 * x],
                          [2 * x, 2 * w, 2 * z, 2 * y],
                          [0.0, -4 * x, -4 * y, 0.0]])
            grad = j.T @ f
            if self.mag is not None and np.linalg.norm(self.mag) > 1e-6:
                m = self.mag / np.linalg.norm(self.mag)
                h = rotation(q) @ m
                bx, bz = math.hypot(h[0], h[1]), h[2]
                r0 = np.array([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)])
                fm = bx * r0 + bz * r2 - m
                d_r0 = np.array([[0.0, -2 * z, 2 * y], [0.0, 2 * y, 2 * z],
                                 [-4 * y, 2 * x, 2 * w], [-4 * z, -2 * w, 2 * x]])  # d/dw..dz
                d_r2 = np.array([[-2 * y, 2 * x, 0.0], [2 * z, 2 * w, -4 * x],
                                 [-2 * w, 2 * z, -4 * y], [2 * x, 2 * y, 0.0]])
                grad = grad + (bx * d_r0 + bz * d_r2) @ fm
            ng = float(np.linalg.norm(grad))
            if ng > 1e-12:
                qdot = qdot - self.beta * grad / ng
        q = q + qdot * dt
        self.q = q / np.linalg.norm(q)
        return self.q


class MadgwickEkf:
    """EKF on x = (q, gyro bias): gyro propagation, Madgwick's quaternion as the measurement."""

    name = "madgwick+ekf"

    def __init__(self, beta: float = 0.002, gyro_sigma: float = math.radians(0.05),
                 bias_sigma: float = math.radians(1e-4), meas_sigma: float = 0.03) -> None:
        self.madgwick = Madgwick(beta)
        self.q_gyro = gyro_sigma**2
        self.q_bias = bias_sigma**2
        self.r = meas_sigma**2
        self.x: np.ndarray | None = None
        self.p = np.diag([1e-4] * 4 + [math.radians(0.01) ** 2] * 3)
        self.t = 0.0

    @property
    def q(self) -> Quat | None:
        return None if self.x is None else self.x[:4]

    def update(self, s: Imu) -> Quat:
        zq = self.madgwick.update(s)
        if self.madgwick.q is None:
            return zq  # no field sample yet: no heading to start from
        if self.x is None:
            self.x, self.t = np.concatenate([zq, np.zeros(3)]), s.t
            return self.x[:4]
        dt = s.t - self.t
        self.t = s.t
        q, b = self.x[:4], self.x[4:]
        wx, wy, wz = s.gyro - b
        omega = np.array([[0.0, -wx, -wy, -wz], [wx, 0.0, wz, -wy],
                          [wy, -wz, 0.0, wx], [wz, wy, -wx, 0.0]])
        f = np.eye(7)
        f[:4, :4] += 0.5 * dt * omega
        qw, qx, qy, qz = q
        # d(q_dot)/d(bias) = -0.5 Xi(q), Xi the quaternion's rate-to-derivative matrix.
        xi = np.array([[-qx, -qy, -qz], [qw, -qz, qy], [qz, qw, -qx], [-qy, qx, qw]])
        f[:4, 4:] = -0.5 * dt * xi
        q_pred = f[:4, :4] @ q
        qn = np.zeros((7, 7))
        qn[:4, :4] = 0.25 * dt * self.q_gyro * (xi @ xi.T)
        qn[4:, 4:] = np.eye(3) * self.q_bias * dt
        p = f @ self.p @ f.T + qn
        if float(zq @ q_pred) < 0.0:
            zq = -zq  # q and -q are one attitude
        k = p[:, :4] @ np.linalg.inv(p[:4, :4] + np.eye(4) * self.r)
        x = np.concatenate([q_pred, b]) + k @ (zq - q_pred)
        self.p = (np.eye(7) - k[:, :4] @ np.eye(4, 7)) @ p
        x[:4] /= np.linalg.norm(x[:4])
        self.x = x
        return x[:4]


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def mean_abs_errors_deg(est: Sequence[Sequence[float]], truth: Sequence[Sequence[float]]
                        ) -> dict[str, float]:
    e = np.degrees(np.abs(wrap(np.array(est, float) - np.array(truth, float))))
    return {"roll": float(e[:, 0].mean()), "pitch": float(e[:, 1].mean()),
            "yaw": float(e[:, 2].mean()), "max": float(e.max())}


@dataclass
class Record:
    """One flight's stream: per tick the registers, the truth and the firmware's estimate."""

    imu: list[Imu]
    truth: list[tuple[float, float, float]]
    firmware: list[tuple[float, float, float]]
    airborne: list[bool]


def compare(rec: Record, rest_s: float) -> dict[str, dict[str, float]]:
    """Mean absolute errors [deg] of the three observers over the airborne part of `rec`."""
    cal = Calibrated(rest_s)
    filters = (Madgwick(), MadgwickEkf())
    est: dict[str, list[tuple[float, float, float]]] = {f.name: [] for f in filters}
    sel: list[int] = []
    for i, s in enumerate(rec.imu):
        c = cal.feed(s)
        if c is None:
            continue
        for f in filters:
            q = f.update(c)
            if rec.airborne[i]:
                est[f.name].append(quat_to_euler(q))
        if rec.airborne[i]:
            sel.append(i)
    truth = [rec.truth[i] for i in sel]
    out = {"complementary (firmware)": mean_abs_errors_deg([rec.firmware[i] for i in sel],
                                                           truth)}
    for f in filters:
        out[f.name] = mean_abs_errors_deg(est[f.name], truth)
    return out
