"""Position feedback for lab controllers: plant truth, or a motion-capture system.

`mocap` (the default) is what a lab flies with: 100 Hz position and attitude with ~1 mm and
~0.2 deg noise, 10 ms latency; velocity is not measured but estimated, as mocap software does,
by a per-axis Kalman filter that is also run forward over the latency. The filter's model input
is the acceleration the controller last asked for (the lab computer knows what it commanded), so
its process noise only has to cover what the command does not explain (wind, thrust error, the
attitude loop's lag) and can be small: 0.5 m/s^2. Measured on the helix (tests/test_lab.py):
3.3 cm/s velocity RMS against 14 cm/s for differenced samples; a filter tuned for manoeuvres
without the input (4 m/s^2) gave 14 cm/s too, which a stiff position loop turns into tilt
jitter (PID at wn 5 rad/s on the helix in default gusts: 10-18 cm RMS with that filter, 1.0 cm
with this one).

`gps-ekf` is the thesis's outdoor sensor set (ch. 5.2): a NEO-6M-like GPS at 5 Hz, the IMU and the
magnetometer, fused on the host: Madgwick + EKF attitude (`lab.estimators`) from the registers
the firmware read, the specific force rotated to NED drives a position/velocity/accel-bias
Kalman filter at 250 Hz, GPS position and velocity correct it at 5 Hz. The GPS error is what
makes a NEO-6M a NEO-6M: a slowly wandering position error (first-order Gauss-Markov, 0.7 m
horizontal / 1.2 m vertical, 20 s correlation) plus 0.15 m white noise, velocity with 0.08 m/s
white noise; no filter can remove the wander, so position errors of decimetres are what this
feedback gives, not centimetres.

With `--connect` (`remote`), the position comes from the server's simulator-truth frames
(LOCAL_POSITION_NED at the rate the server sends them) as they arrive, through the same Kalman
filter as `mocap`.
"""

from __future__ import annotations

import math
import struct
from collections import deque
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from megafc.lab import estimators
from megafc.lab.controllers.base import State
from megafc.plant.sensors import ACCEL_LSB_PER_G, GRAVITY, MagConfig


class Feedback(Protocol):
    name: str

    def command(self, accel: np.ndarray) -> None: ...

    def observe(self, t: float, st: Sequence[float], veh: Any) -> None: ...

    def state(self, t: float) -> State: ...


class Truth:
    name = "truth"

    def __init__(self, rng: np.random.Generator) -> None:
        del rng

    def command(self, accel: np.ndarray) -> None:
        del accel

    def observe(self, t: float, st: Sequence[float], veh: Any = None) -> None:
        p = np.array(st[0:3])
        self._s = State(t, p, np.array(st[3:6]), st[6], st[7], st[8], p, t)

    def state(self, t: float) -> State:
        return self._s


class ImuStream:
    """The board's acceleration as a telemetry stream would carry it: the IMU's specific force
    (level-trimmed at rest, as the firmware's calibration does) rotated to NED by the
    firmware's attitude estimate, plus gravity, averaged over each 20 ms and delivered 50 Hz
    one period late (SCALED_IMU + ATTITUDE at 50 Hz are ~3.7 kB/s of the 11.5 kB/s line)."""

    def __init__(self, rate_hz: float = 50.0, rest_s: float = 2.5) -> None:
        self.period = 1.0 / rate_hz
        self.rest_s = rest_s
        self._rest = [0.0, 0.0, 0.0, 0]  # sum of the specific force at rest, and the count
        self._trim: tuple[float, float, float] | None = None
        self._sum = [0.0, 0.0, 0.0]
        self._n = 0
        self._next = 0.0
        self._pending: tuple[float, float, np.ndarray] | None = None  # (deliver at, t, a)
        self.latest: tuple[np.ndarray, float] | None = None

    def observe(self, t: float, veh: Any) -> None:
        # Every tick: plain floats and struct (numpy's per-call cost on 3-vectors was an eighth
        # of a lab flight). The same arithmetic as estimators.decode / Calibrated / rotation.
        raw = getattr(veh, "raw", None)
        if raw is None:
            return
        ax, ay, az = _ACC.unpack_from(raw.mpu)
        fx, fy, fz = ax * _K_ACC, -ay * _K_ACC, -az * _K_ACC  # MPU FLU -> body FRD
        trim = self._trim
        if trim is None:
            rest = self._rest
            if raw.t < self.rest_s:
                rest[0] += fx
                rest[1] += fy
                rest[2] += fz
                rest[3] += 1
            else:
                n = rest[3]
                trim = self._trim = ((rest[0] / n, rest[1] / n, rest[2] / n + GRAVITY) if n
                                     else (0.0, 0.0, 0.0))  # the board sits level
        if trim is not None:
            fx, fy, fz = fx - trim[0], fy - trim[1], fz - trim[2]
            fw = veh.firmware()
            cr, sr = math.cos(fw.roll), math.sin(fw.roll)
            cp, sp = math.cos(fw.pitch), math.sin(fw.pitch)
            cy, sy = math.cos(fw.yaw), math.sin(fw.yaw)
            # body -> NED (ZYX Euler), plus gravity
            s = self._sum
            s[0] += cp * cy * fx + (sr * sp * cy - cr * sy) * fy + (cr * sp * cy + sr * sy) * fz
            s[1] += cp * sy * fx + (sr * sp * sy + cr * cy) * fy + (cr * sp * sy - sr * cy) * fz
            s[2] += -sp * fx + sr * cp * fy + cr * cp * fz + GRAVITY
            self._n += 1
        if self._pending is not None and t + 1e-9 >= self._pending[0]:
            self.latest = (self._pending[2], self._pending[1])
            self._pending = None
        if t + 1e-9 >= self._next:
            self._next += self.period
            if self._n:
                n = self._n
                self._pending = (t + self.period, t, np.array(self._sum) / n)
            self._sum = [0.0, 0.0, 0.0]
            self._n = 0


_ACC = struct.Struct(">hhh")
_K_ACC = GRAVITY / ACCEL_LSB_PER_G


class Mocap:
    name = "mocap"

    def __init__(self, rng: np.random.Generator, rate_hz: float = 100.0, pos_sigma: float = 1e-3,
                 att_sigma: float = math.radians(0.2), latency: float = 0.010,
                 accel_sigma: float = 0.5) -> None:
        self.imu = ImuStream()
        self.rng = rng
        self.period = 1.0 / rate_hz
        self.pos_sigma = pos_sigma
        self.att_sigma = att_sigma
        self.latency = latency
        self.q = accel_sigma**2  # process noise: white acceleration [m^2/s^4 per Hz]
        self._frames: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._next = 0.0
        self._x = np.zeros((3, 2))  # per axis: position, velocity
        self._P = np.tile(np.diag([1.0, 1.0]), (3, 1, 1))
        self._t_est = -1.0
        self._att = np.zeros(3)
        self._u = np.zeros(3)  # commanded acceleration, NED, gravity excluded
        self._raw: tuple[np.ndarray | None, float] = (None, 0.0)

    def command(self, accel: np.ndarray) -> None:
        """The acceleration the controller asked for from now on (the filter's model input)."""
        self._u = np.asarray(accel, float)

    def observe(self, t: float, st: Sequence[float], veh: Any = None) -> None:
        """Plant truth at time t; a camera frame is taken every period, delivered late."""
        if veh is not None:
            self.imu.observe(t, veh)
        if t + 1e-9 >= self._next:
            self._next += self.period
            p = np.array(st[0:3]) + self.rng.normal(0.0, self.pos_sigma, 3)
            a = np.array(st[6:9]) + self.rng.normal(0.0, self.att_sigma, 3)
            self._frames.append((t + self.latency, p, a))
        while self._frames and self._frames[0][0] <= t + 1e-9:
            t_deliv, p, a = self._frames.popleft()
            self.measure(t_deliv - self.latency, p, a)

    def measure(self, t_meas: float, p: np.ndarray, att: np.ndarray) -> None:
        """One position (and attitude) measurement taken at t_meas."""
        if t_meas <= self._t_est:
            return
        self._update(t_meas, p)
        self._att = np.asarray(att, float)
        self._raw = (np.asarray(p, float), t_meas)

    def _update(self, t_meas: float, p: np.ndarray) -> None:
        if self._t_est < 0.0:
            self._x[:, 0] = p
            self._t_est = t_meas
            return
        dt = t_meas - self._t_est
        self._t_est = t_meas
        # Per axis, a 2-state filter written out in floats (numpy on 2x2 matrices costs more
        # in call overhead than in arithmetic): x = F x + B u, P = F P F' + Q, then the update.
        q11, q12, q22 = self.q * dt**3 / 3, self.q * dt**2 / 2, self.q * dt
        r = self.pos_sigma**2
        xs, ps = self._x, self._P
        for i in range(3):
            u = float(self._u[i])
            x0, x1 = float(xs[i, 0]), float(xs[i, 1])
            x0, x1 = x0 + dt * x1 + 0.5 * dt * dt * u, x1 + dt * u
            p00, p01, p11 = float(ps[i, 0, 0]), float(ps[i, 0, 1]), float(ps[i, 1, 1])
            p00, p01, p11 = (p00 + 2 * dt * p01 + dt * dt * p11 + q11, p01 + dt * p11 + q12,
                             p11 + q22)
            s_inn = p00 + r
            k0, k1 = p00 / s_inn, p01 / s_inn
            innov = float(p[i]) - x0
            xs[i, 0], xs[i, 1] = x0 + k0 * innov, x1 + k1 * innov
            ps[i, 0, 0], ps[i, 0, 1], ps[i, 1, 0], ps[i, 1, 1] = (
                p00 - k0 * p00, p01 - k0 * p01, p01 - k0 * p01, p11 - k1 * p01)

    def state(self, t: float) -> State:
        """The estimate run forward from the last (late) frame to now."""
        dt = max(t - self._t_est, 0.0)
        p = self._x[:, 0] + self._x[:, 1] * dt + self._u * (dt * dt / 2.0)
        a_meas, t_acc = self.imu.latest if self.imu.latest is not None else (None, 0.0)
        return State(t, p, self._x[:, 1] + self._u * dt, float(self._att[0]), float(self._att[1]),
                     float(self._att[2]), self._raw[0], self._raw[1], a_meas, t_acc)


class Remote(Mocap):
    """A server's truth frames as they arrive over the link (see the module's docstring)."""

    name = "remote"

    def __init__(self, rng: np.random.Generator) -> None:
        super().__init__(rng, pos_sigma=2e-3, accel_sigma=1.0)

    def observe(self, t: float, st: Sequence[float], veh: Any = None) -> None:
        frame = veh.truth_frame() if veh is not None else None
        if frame is not None:
            t_meas, pos, att = frame
            self.measure(t_meas, pos, att)


class GpsEkf:
    """GPS (5 Hz) + IMU + magnetometer, fused on the host (see the module's docstring)."""

    name = "gps-ekf"

    def __init__(self, rng: np.random.Generator, rate_hz: float = 5.0,
                 wander_xy: float = 0.7, wander_z: float = 1.2, wander_tau: float = 20.0,
                 white_sigma: float = 0.15, vel_sigma: float = 0.08, rest_s: float = 2.5,
                 mag_cfg: MagConfig | None = None) -> None:
        self.rng = rng
        self.period = 1.0 / rate_hz
        self.wander_sigma = np.array([wander_xy, wander_xy, wander_z])
        self.wander_tau = wander_tau
        self.white = white_sigma
        self.vel_sigma = vel_sigma
        self.mag_cfg = mag_cfg if mag_cfg is not None else MagConfig()
        self.cal = estimators.Calibrated(rest_s)
        self.att = estimators.MadgwickEkf()
        self._wander = np.zeros(3)
        self._next = 0.0
        self._t = -1.0
        self._x = np.zeros(9)  # position, velocity, accel bias (NED)
        self._P = np.diag([1.0] * 3 + [0.1] * 3 + [0.04] * 3)
        self._q_acc = 0.3**2  # what the IMU's noise and the attitude error add [m^2/s^4 / Hz]
        self._q_bias = 0.01**2
        self._euler = (0.0, 0.0, 0.0)
        self._raw: tuple[np.ndarray | None, float] = (None, 0.0)
        self._u = np.zeros(3)

    def command(self, accel: np.ndarray) -> None:
        self._u = np.asarray(accel, float)  # kept only for the prediction before the IMU starts

    def observe(self, t: float, st: Sequence[float], veh: Any = None) -> None:
        raw = getattr(veh, "raw", None)
        if raw is None:
            raise ValueError("gps-ekf feedback needs the vehicle's sensor registers (in-process)")
        cfg = getattr(veh, "sensor_config", None)
        mag_cfg = cfg.mag if cfg is not None else self.mag_cfg  # the iron model it flies with
        imu = self.cal.feed(estimators.decode(raw.t, raw.mpu, raw.mag, mag_cfg))
        if self._t < 0.0:
            self._x[0:3] = np.array(st[0:3])  # the GPS fix on the ground before take-off
            self._t = t
        if imu is not None:
            q = self.att.update(imu)
            self._euler = estimators.quat_to_euler(q)
            on_ground = bool(getattr(veh, "on_ground", False))
            a_ned = (np.zeros(3) if on_ground else
                     estimators.rotation(q) @ imu.acc + np.array([0.0, 0.0, GRAVITY]))
            self._predict(t - self._t, a_ned)
        self._t = t
        if t + 1e-9 >= self._next:
            self._next += self.period
            a = math.exp(-self.period / self.wander_tau)
            self._wander = (a * self._wander + math.sqrt(1 - a * a) * self.wander_sigma
                            * self.rng.normal(size=3))
            p = np.array(st[0:3]) + self._wander + self.rng.normal(0.0, self.white, 3)
            v = np.array(st[3:6]) + self.rng.normal(0.0, self.vel_sigma, 3)
            self._correct(p, v)
            self._raw = (p, t)

    def _predict(self, dt: float, a_ned: np.ndarray) -> None:
        if dt <= 0.0:
            return
        f = np.eye(9)
        f[0:3, 3:6] = np.eye(3) * dt
        f[3:6, 6:9] = -np.eye(3) * dt
        f[0:3, 6:9] = -np.eye(3) * dt * dt / 2
        acc = a_ned - self._x[6:9]
        self._x[0:3] += self._x[3:6] * dt + acc * dt * dt / 2
        self._x[3:6] += acc * dt
        q = np.zeros((9, 9))
        q[3:6, 3:6] = np.eye(3) * self._q_acc * dt
        q[6:9, 6:9] = np.eye(3) * self._q_bias * dt
        self._P = f @ self._P @ f.T + q

    def _correct(self, p: np.ndarray, v: np.ndarray) -> None:
        h = np.zeros((6, 9))
        h[0:3, 0:3] = np.eye(3)
        h[3:6, 3:6] = np.eye(3)
        # The filter is told the GPS's total position error, wander included: it cannot tell
        # the wander from the truth, only weight it.
        r = np.diag([*(self.wander_sigma**2 + self.white**2), *([self.vel_sigma**2] * 3)])
        s = h @ self._P @ h.T + r
        k = self._P @ h.T @ np.linalg.inv(s)
        self._x = self._x + k @ (np.concatenate([p, v]) - h @ self._x)
        self._P = (np.eye(9) - k @ h) @ self._P

    def state(self, t: float) -> State:
        r, pch, y = self._euler
        return State(t, self._x[0:3].copy(), self._x[3:6].copy(), r, pch, y, self._raw[0],
                     self._raw[1])


FEEDBACK = ("mocap", "truth", "gps-ekf")


def make_feedback(name: str, rng: np.random.Generator, remote: bool = False) -> Feedback:
    if remote:
        if name not in ("mocap", "truth"):
            raise ValueError(f"--connect flies on the server's truth frames; {name!r} needs "
                             "the sensor registers of an in-process flight")
        return Remote(rng)
    if name == "mocap":
        return Mocap(rng)
    if name == "truth":
        return Truth(rng)
    if name == "gps-ekf":
        return GpsEkf(rng)
    raise ValueError(f"unknown feedback {name!r} ({', '.join(FEEDBACK)})")
