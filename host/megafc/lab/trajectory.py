"""Reference trajectories with their derivatives (for feed-forward), in the plant's NED frame.

Every trajectory is sampled as `Ref(p, v, a, yaw)`: position [m], velocity [m/s], acceleration
[m/s^2] (NED: z down, so climbing is negative z), and a yaw reference [rad]. The thesis gives
them with z up; they are converted here once, and flown above a base altitude so that the
runner can take off to the start point and land at the end.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

Vec = np.ndarray


@dataclass(frozen=True)
class Ref:
    p: Vec
    v: Vec
    a: Vec
    j: Vec = field(default_factory=lambda: np.zeros(3))  # jerk [m/s^3]
    yaw: float = 0.0


@dataclass(frozen=True)
class Trajectory:
    name: str
    duration: float  # s
    sample: Callable[[float], Ref]
    rms_window: tuple[float, float]  # s: the part of the run the errors are scored over
    description: str

    @property
    def start(self) -> Ref:
        return self.sample(0.0)


def _up(x: float, y: float, z_up: float) -> Vec:
    return np.array([x, y, -z_up])


def helix(base_alt: float = 1.0, duration: float = 20.0) -> Trajectory:
    """Thesis Eq. 5.121: x = 5 cos(pi t / 9), y = 5 sin(pi t / 9), z = t (above base_alt)."""
    w = math.pi / 9.0

    def f(t: float) -> Ref:
        c, s = math.cos(w * t), math.sin(w * t)
        return Ref(_up(5 * c, 5 * s, base_alt + t), _up(-5 * w * s, 5 * w * c, 1.0),
                   _up(-5 * w * w * c, -5 * w * w * s, 0.0),
                   _up(5 * w**3 * s, -5 * w**3 * c, 0.0))

    return Trajectory("helix", duration, f, (3.0, min(18.0, duration)),
                      f"helix of radius 5 m, one turn in 18 s, climbing 1 m/s from {base_alt} m")


def lissajous(base_alt: float = 1.0, duration: float = 30.0) -> Trajectory:
    """Thesis ch. 3: x = 5 cos(0.35 t), y = 10 sin(0.28 t), z = 8 (1 - exp(-0.35 t))."""

    def f(t: float) -> Ref:
        e = math.exp(-0.35 * t)
        return Ref(_up(5 * math.cos(0.35 * t), 10 * math.sin(0.28 * t), base_alt + 8 * (1 - e)),
                   _up(-1.75 * math.sin(0.35 * t), 2.8 * math.cos(0.28 * t), 2.8 * e),
                   _up(-0.6125 * math.cos(0.35 * t), -0.784 * math.sin(0.28 * t), -0.98 * e),
                   _up(0.214375 * math.sin(0.35 * t), -0.21952 * math.cos(0.28 * t), 0.343 * e))

    return Trajectory("lissajous", duration, f, (3.0, duration),
                      "Lissajous 5 m x 10 m, climbing to 8 m above the start")


def line(length: float = 4.0, duration: float = 5.0, alt: float = 1.5) -> Trajectory:
    """A straight line along x, flown as one minimum-jerk move, then held (a test trajectory)."""
    seg = min_jerk(_up(0.0, 0.0, alt), _up(length, 0.0, alt), duration)

    return Trajectory("line", duration + 2.0, seg, (0.0, duration + 2.0),
                      f"straight line, {length} m along x in {duration} s, {alt} m up")


def hover(alt: float = 1.5, duration: float = 8.0) -> Trajectory:
    """Hold one point (a test trajectory)."""

    def f(t: float) -> Ref:
        return Ref(_up(0.0, 0.0, alt), np.zeros(3), np.zeros(3))

    return Trajectory("hover", duration, f, (1.0, duration), f"hold a point {alt} m up")


def min_jerk(p0: Vec, p1: Vec, duration: float) -> Callable[[float], Ref]:
    """Rest-to-rest minimum-jerk segment p0 -> p1 (s = 10 r^3 - 15 r^4 + 6 r^5, r = t / T)."""
    d = np.asarray(p1, float) - np.asarray(p0, float)

    def f(t: float) -> Ref:
        r = min(max(t / duration, 0.0), 1.0)
        s = 10 * r**3 - 15 * r**4 + 6 * r**5
        ds = (30 * r**2 - 60 * r**3 + 30 * r**4) / duration
        dds = (60 * r - 180 * r**2 + 120 * r**3) / duration**2
        ddds = (60 - 360 * r + 360 * r**2) / duration**3 if 0.0 < t < duration else 0.0
        return Ref(p0 + s * d, ds * d, dds * d, ddds * d)

    return f


NAMES = ("helix", "lissajous", "line", "hover")


def build(name: str) -> Trajectory:
    if name == "helix":
        return helix()
    if name == "lissajous":
        return lissajous()
    if name == "line":
        return line()
    if name == "hover":
        return hover()
    raise ValueError(f"unknown trajectory {name!r} (one of {', '.join(NAMES)})")
