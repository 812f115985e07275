"""The `handheld` pilot: a person turning the disarmed vehicle through every orientation for a
magnetometer calibration (kinematically: the plant is placed, not flown).

The motion: still and level for the start-up gyro calibration, then the vehicle is turned round
(yaw, 36 deg/s) while being rolled over slowly (a full roll in 24 s) with the nose rocking up and
down (+-50 deg, 13 s period) -- the way a person works through nose down, on each side, upside
down, while turning it round. The body rates given to the gyro are the exact ones of this Euler
motion, and the accelerometer reads the hand holding it up (-g in body axes), so the firmware's
estimate follows the real orientation. The field it senses is the plant's Earth field with the
plant's hard- and soft-iron distortion; `distortion()` builds a different one from a JSON file
or a seed.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from megafc.plant.sensors import MagConfig, Mat3, Vec3

if TYPE_CHECKING:
    from megafc.plant import Quadrotor

STILL_S = 3.0
YAW_PERIOD_S = 10.0
ROLL_PERIOD_S = 24.0
PITCH_PERIOD_S = 13.0
PITCH_AMP = math.radians(50.0)


class Handheld:
    def __init__(self, start_s: float = STILL_S) -> None:
        self.start_s = start_s
        self.done = False  # never: the person keeps turning until the calibration ends

    def pose(self, t: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(roll, pitch, yaw) [rad] and body rates (p, q, r) [rad/s] at time t [s]."""
        s = max(0.0, t - self.start_s)
        moving = t > self.start_s
        wy, wr, wp = (2 * math.pi / YAW_PERIOD_S, 2 * math.pi / ROLL_PERIOD_S,
                      2 * math.pi / PITCH_PERIOD_S)
        phi = wr * s
        theta = PITCH_AMP * math.sin(wp * s)
        psi = wy * s
        dphi, dtheta, dpsi = (wr, PITCH_AMP * wp * math.cos(wp * s), wy) if moving else (0, 0, 0)
        sph, cph = math.sin(phi), math.cos(phi)
        sth, cth = math.sin(theta), math.cos(theta)
        p = dphi - dpsi * sth
        q = dtheta * cph + dpsi * sph * cth
        r = -dtheta * sph + dpsi * cph * cth
        wrap = math.remainder
        return (wrap(phi, 2 * math.pi), theta, wrap(psi, 2 * math.pi)), (p, q, r)

    def move(self, plant: Quadrotor, t: float) -> None:
        euler, rates = self.pose(t)
        plant.hold(euler, rates)


def _vec3(xs: Any) -> Vec3 | None:
    v = [float(x) for x in xs]
    return (v[0], v[1], v[2]) if len(v) == 3 else None


def _mat3(rows: Any) -> Mat3 | None:
    m = [_vec3(r) for r in rows]
    if len(m) != 3:
        return None
    a, b, c = m
    return None if a is None or b is None or c is None else (a, b, c)


def distortion(base: MagConfig, file: Path | None = None, seed: int | None = None) -> MagConfig:
    """The plant's magnetometer with another hard/soft iron: from a JSON file
    {"hard_iron_ut": [3], "soft_iron": [[3] x 3]} (AK8963 axes, uT) or random from a seed
    (offsets up to 30 uT, soft iron within 8 % of identity, symmetric)."""
    if file is not None:
        d = json.loads(Path(file).read_text())
        hard = _vec3(d.get("hard_iron_ut", base.hard_iron_ut))
        soft = _mat3(d.get("soft_iron", base.soft_iron))
        if hard is None or soft is None:
            raise ValueError(f"{file}: hard_iron_ut needs 3 values, soft_iron 3x3")
        return replace(base, hard_iron_ut=hard, soft_iron=soft)
    if seed is not None:
        rng = np.random.default_rng(seed)
        hard = _vec3(rng.uniform(-30.0, 30.0, 3))  # first: a seed keeps its distortion
        a = rng.uniform(-0.08, 0.08, (3, 3))
        soft = _mat3(np.eye(3) + 0.5 * (a + a.T))
        assert hard is not None and soft is not None  # 3 and 3x3 by construction
        return replace(base, hard_iron_ut=hard, soft_iron=soft)
    return base


def true_calibration(cfg: MagConfig) -> dict[str, Any]:
    """The calibration that undoes cfg's distortion in the firmware's body axes and units:
    offset b [mG] and W (det 1), with field strength [mG]."""
    p = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # AK8963 -> body
    s = p @ np.asarray(cfg.soft_iron) @ p.T
    b = p @ np.asarray(cfg.hard_iron_ut) * 10.0
    w = np.linalg.inv(s)
    g = np.linalg.det(w) ** (1.0 / 3.0)
    return {"offset_mG": b.tolist(), "soft_iron": (w / g).tolist(),
            "field_mG": float(cfg.field_ut * 10.0 / g)}


def serve_options(args: object) -> dict[str, Any]:
    """SimVehicle options of `megafc sil --serve`: with --scenario magcal a person turns the
    vehicle; --mag-distortion FILE / --mag-seed N change the magnetometer's distortion."""
    from megafc.plant.sensors import SensorConfig

    file = getattr(args, "mag_distortion", None)
    seed = getattr(args, "mag_seed", None)
    opts: dict[str, Any] = {}
    if file is not None or seed is not None:
        opts["mag"] = distortion(SensorConfig().mag, file, seed)
    if getattr(args, "scenario", None) == "magcal":
        opts["hand"] = Handheld()
    return opts


def report_params(path: Path) -> dict[str, float]:
    """Firmware parameters of an accepted `megafc magcal` report."""
    rep = json.loads(Path(path).read_text())
    if not rep.get("accepted"):
        raise ValueError(f"{path}: the calibration was refused ({rep.get('reason')})")
    return calibration_params(rep)


def calibration_params(rep: dict[str, Any]) -> dict[str, float]:
    """MAG_* parameters of a calibration {offset_mG, soft_iron, field_mG}."""
    o, w = rep["offset_mG"], rep["soft_iron"]
    return {"MAG_OFS_X": o[0], "MAG_OFS_Y": o[1], "MAG_OFS_Z": o[2], "MAG_SI_XX": w[0][0],
            "MAG_SI_YY": w[1][1], "MAG_SI_ZZ": w[2][2], "MAG_SI_XY": w[0][1],
            "MAG_SI_XZ": w[0][2], "MAG_SI_YZ": w[1][2], "MAG_FIELD": float(rep["field_mG"])}
