"""Synthetic magnetometer samples with a known distortion (body axes, mG)."""

from __future__ import annotations

import numpy as np

FIELD = 480.0
NOISE = 3.0


def distortion(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(offset b [mG], symmetric soft iron S): raw = S @ field_vector + b."""
    rng = np.random.default_rng(1000 + seed)
    b = rng.uniform(-400.0, 400.0, 3)
    a = rng.uniform(-0.08, 0.08, (3, 3))
    s = np.eye(3) + 0.5 * (a + a.T)
    return b, s


def truth_w(s: np.ndarray) -> np.ndarray:
    """The calibration matrix the fit should find: S^-1 normalised to det 1."""
    w = np.linalg.inv(s)
    return w / np.linalg.det(w) ** (1.0 / 3.0)


def directions(n: int, rng: np.random.Generator, zmin: float = -1.0,
               zmax: float = 1.0) -> np.ndarray:
    """n unit vectors uniform on the sphere, within zmin <= z <= zmax."""
    z = rng.uniform(zmin, zmax, n)
    az = rng.uniform(0.0, 2 * np.pi, n)
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(az), r * np.sin(az), z])


def samples(seed: int, n: int = 1000, noise: float = NOISE, zmin: float = -1.0,
            zmax: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(raw samples, true offset, true W)."""
    rng = np.random.default_rng(seed)
    b, s = distortion(seed)
    u = directions(n, rng, zmin, zmax) * FIELD
    m = u @ s.T + b + rng.normal(0.0, noise, (n, 3))
    return m, b, truth_w(s)


def level_only(seed: int, n: int = 600) -> np.ndarray:
    """A log of level flight: yaw turns only, the field's dip fixed (60 deg)."""
    rng = np.random.default_rng(seed)
    b, s = distortion(seed)
    psi = rng.uniform(0.0, 2 * np.pi, n)
    h, v = FIELD * np.cos(np.radians(60)), FIELD * np.sin(np.radians(60))
    u = np.column_stack([h * np.cos(psi), -h * np.sin(psi), np.full(n, v)])
    return u @ s.T + b + rng.normal(0.0, NOISE, (n, 3))


def errors(offset: np.ndarray, w: np.ndarray, b: np.ndarray, wt: np.ndarray
           ) -> tuple[float, float]:
    """(offset error in % of the field, soft iron relative Frobenius error in %)."""
    return (100.0 * float(np.linalg.norm(np.asarray(offset) - b)) / FIELD,
            100.0 * float(np.linalg.norm(np.asarray(w) - wt) / np.linalg.norm(wt)))
