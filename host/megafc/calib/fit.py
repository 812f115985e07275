"""Hard- and soft-iron fit of magnetometer samples: sphere, ellipsoid, geometric refinement.

Model (the firmware's): m_cal = W (m_raw - b), W symmetric positive definite, |m_cal| = field.
The field strength and W's overall scale cannot both be observed from the shape of the samples,
so W is normalised to det W = 1 and the strength is reported as ``field_mG``.

1. Sphere: linear least squares |m|^2 = 2 c.m + d gives a centre and radius (also the scale of
   the working coordinates, so the algebra below is well conditioned).
2. Ellipsoid: algebraic least squares u'Au + 2g'u = 1 (9 unknowns) in those coordinates; the
   centre is -A^-1 g and W the symmetric square root of the normalised A.
3. Refinement: Gauss-Newton on the geometric residual |L (m - b)| - 1 (b and the six entries of
   a symmetric L), starting from 2, so the reported fitness (RMS of |m_cal| - field, mG) is the
   quantity the fit minimised.

Refusals, each with its reason, before or after fitting: too few samples, NaN or infinite
values, saturated readings, coverage too poor (an ellipsoid through a band of directions -- a
log of level flight -- is not determined), and fits outside the sanity bounds ArduPilot puts on
its compass fit (field 150..950 mG, offsets within 1800 mG, soft-iron diagonal 0.2..5 and
off-diagonal within 1, fitness at most 16 mG).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

SECTORS = 80  # 10 equal-height z bands x 8 azimuth octants (the firmware's sectors)
MIN_SAMPLES = 100
MIN_COVERAGE_PCT = 60.0
FIELD_MIN_MG, FIELD_MAX_MG = 150.0, 950.0
OFFSET_MAX_MG = 1800.0
DIAG_MIN, DIAG_MAX, OFFDIAG_MAX = 0.2, 5.0, 1.0
FITNESS_MAX_MG = 16.0
SATURATED_MG = 32767.0 * 0.999  # RAW_IMU int16 limits (an AK8963 overflow reads full scale)
_BAND_EDGES = np.array([0.04, 0.16, 0.36, 0.64])  # (0.2, 0.4, 0.6, 0.8)^2


@dataclass
class Limits:
    min_samples: int = MIN_SAMPLES
    min_coverage_pct: float = MIN_COVERAGE_PCT
    max_fitness_mg: float = FITNESS_MAX_MG


@dataclass
class FitResult:
    accepted: bool
    reason: str = ""
    offset_mG: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    soft_iron: list[list[float]] = field(
        default_factory=lambda: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    fitness_mG: float = float("nan")
    field_mG: float = float("nan")
    samples: int = 0
    coverage_pct: float = 0.0
    sphere: dict[str, object] = field(default_factory=dict)
    fit_ms: float = 0.0

    def as_dict(self) -> dict[str, object]:
        d: dict[str, object] = {
            "accepted": self.accepted,
            "offset_mG": [round(x, 3) for x in self.offset_mG],
            "soft_iron": [[round(x, 6) for x in row] for row in self.soft_iron],
            "fitness_mG": _num(self.fitness_mG, 4),
            "field_mG": _num(self.field_mG, 3),
            "samples": self.samples,
            "coverage_pct": round(self.coverage_pct, 1),
            "sphere": self.sphere,
            "fit_ms": round(self.fit_ms, 2),
        }
        if not self.accepted:
            d["reason"] = self.reason
        return d

    def params(self) -> dict[str, float]:
        """The firmware parameters of an accepted fit."""
        w = self.soft_iron
        return {"MAG_OFS_X": self.offset_mG[0], "MAG_OFS_Y": self.offset_mG[1],
                "MAG_OFS_Z": self.offset_mG[2], "MAG_SI_XX": w[0][0], "MAG_SI_YY": w[1][1],
                "MAG_SI_ZZ": w[2][2], "MAG_SI_XY": w[0][1], "MAG_SI_XZ": w[0][2],
                "MAG_SI_YZ": w[1][2], "MAG_FIELD": self.field_mG}


def _num(x: float, nd: int) -> float | None:
    return None if not math.isfinite(x) else round(float(x), nd)


# ---- coverage --------------------------------------------------------------------------------
def sectors(u: np.ndarray) -> np.ndarray:
    """Sector index 0..79 of each direction (rows of u), the firmware's magcal_sector()."""
    u = np.atleast_2d(np.asarray(u, dtype=float))
    n2 = np.einsum("ij,ij->i", u, u)
    z2 = u[:, 2] ** 2
    above = (z2[:, None] > _BAND_EDGES[None, :] * n2[:, None]).sum(axis=1)
    band = np.where(u[:, 2] >= 0.0, 5 + above, 4 - above)
    octant = ((u[:, 0] < 0) * 4 + (u[:, 1] < 0) * 2 + (np.abs(u[:, 1]) > np.abs(u[:, 0])))
    return (band * 8 + octant).astype(int)


def sector_centres() -> np.ndarray:
    """A unit direction inside each sector (for 'turn towards' hints)."""
    out = np.zeros((SECTORS, 3))
    zc = np.array([-0.9, -0.7, -0.5, -0.3, -0.1, 0.1, 0.3, 0.5, 0.7, 0.9])
    for s in range(SECTORS):
        band, octant = divmod(s, 8)
        sx = -1.0 if octant & 4 else 1.0
        sy = -1.0 if octant & 2 else 1.0
        az = math.radians(67.5 if octant & 1 else 22.5)
        z = zc[band]
        r = math.sqrt(1.0 - z * z)
        out[s] = (sx * r * math.cos(az), sy * r * math.sin(az), z)
    return out


def coverage_pct(u: np.ndarray) -> float:
    if len(u) == 0:
        return 0.0
    return 100.0 * len(np.unique(sectors(u))) / SECTORS


def select_spread(m: np.ndarray, min_dist: float) -> np.ndarray:
    """Indices of the samples kept when each must be min_dist from every one kept before."""
    if len(m) == 0 or min_dist <= 0.0:
        return np.arange(len(m))
    kept = np.empty((len(m), 3))
    idx: list[int] = []
    d2 = min_dist * min_dist
    for i, row in enumerate(m):
        if idx:
            diff = kept[: len(idx)] - row
            if np.einsum("ij,ij->i", diff, diff).min() < d2:
                continue
        kept[len(idx)] = row
        idx.append(i)
    return np.asarray(idx, dtype=int)


# ---- fits ------------------------------------------------------------------------------------
def fit_sphere(m: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and radius of the least-squares sphere |m - c| = r (algebraic form)."""
    a = np.column_stack([2.0 * m, np.ones(len(m))])
    rhs = np.einsum("ij,ij->i", m, m)
    sol, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    c = sol[:3]
    r2 = sol[3] + c @ c
    return c, math.sqrt(r2) if r2 > 0 else float("nan")


def _sym(p: np.ndarray) -> np.ndarray:
    return np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])


def _sqrtm_spd(a: np.ndarray) -> np.ndarray | None:
    lam, v = np.linalg.eigh(a)
    if not np.all(lam > 0.0):
        return None
    return (v * np.sqrt(lam)) @ v.T


def fit_ellipsoid(m: np.ndarray, centre: np.ndarray, scale: float
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """Algebraic ellipsoid: (offset, L) with |L (m - offset)| = 1 on the ellipsoid, or None."""
    u = (m - centre) / scale
    x, y, z = u.T
    d = np.column_stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y,
                         2 * z])
    p, *_ = np.linalg.lstsq(d, np.ones(len(u)), rcond=None)
    a = _sym(p[:6])
    g = p[6:]
    try:
        uc = -np.linalg.solve(a, g)
    except np.linalg.LinAlgError:
        return None
    k = 1.0 + uc @ a @ uc
    if not k > 0.0:
        return None
    lmat = _sqrtm_spd(a / k)
    if lmat is None:
        return None
    return centre + uc * scale, lmat / scale


def refine(m: np.ndarray, b: np.ndarray, lmat: np.ndarray, iterations: int = 8
           ) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Newton on r_i = |L (m_i - b)| - 1; L symmetric (xx yy zz xy xz yz)."""
    p = np.array([lmat[0, 0], lmat[1, 1], lmat[2, 2], lmat[0, 1], lmat[0, 2], lmat[1, 2]])
    b = b.copy()
    for _ in range(iterations):
        lm = _sym(p)
        u = m - b
        v = u @ lm  # L symmetric: rows are (L u_i)'
        n = np.linalg.norm(v, axis=1)
        r = n - 1.0
        vn = v / n[:, None]
        jac = np.empty((len(m), 9))
        jac[:, 0:3] = -(vn @ lm)
        jac[:, 3] = vn[:, 0] * u[:, 0]
        jac[:, 4] = vn[:, 1] * u[:, 1]
        jac[:, 5] = vn[:, 2] * u[:, 2]
        jac[:, 6] = vn[:, 0] * u[:, 1] + vn[:, 1] * u[:, 0]
        jac[:, 7] = vn[:, 0] * u[:, 2] + vn[:, 2] * u[:, 0]
        jac[:, 8] = vn[:, 1] * u[:, 2] + vn[:, 2] * u[:, 1]
        step, *_ = np.linalg.lstsq(jac, -r, rcond=None)
        b = b + step[:3]
        p = p + step[3:]
        if np.abs(step[3:]).max() < 1e-10 * np.abs(p).max() and \
                np.abs(step[:3]).max() < 1e-7:
            break
    return b, _sym(p)


def validate(m: np.ndarray, limits: Limits) -> str:
    """Reason the samples cannot be fitted, or ''."""
    if m.ndim != 2 or m.shape[1] != 3:
        return "samples must be rows of mx, my, mz"
    bad = ~np.isfinite(m).all(axis=1)
    if bad.any():
        return f"{int(bad.sum())} of {len(m)} samples are NaN or infinite"
    sat = (np.abs(m) >= SATURATED_MG).any(axis=1)
    if sat.any():
        return (f"{int(sat.sum())} of {len(m)} samples are saturated (|value| at the sensor's "
                "limit): a magnet or steel too close to the board")
    if len(m) < limits.min_samples:
        return f"too few samples: {len(m)} < {limits.min_samples}; turn the vehicle longer"
    return ""


def fit(m_in: np.ndarray, limits: Limits | None = None, min_dist: float = 0.0) -> FitResult:
    """The whole calibration of samples m_in [mG] (rows mx, my, mz)."""
    t0 = time.perf_counter()
    limits = limits or Limits()
    m = np.asarray(m_in, dtype=float)
    reason = validate(m, limits)
    if reason:
        return FitResult(False, reason, samples=len(m) if m.ndim == 2 else 0,
                         fit_ms=(time.perf_counter() - t0) * 1e3)
    if min_dist > 0.0:
        m = m[select_spread(m, min_dist)]
        if len(m) < limits.min_samples:
            return FitResult(False, f"too few distinct samples: {len(m)} < "
                                    f"{limits.min_samples} once closer than {min_dist:g} mG to "
                                    "another are dropped; turn the vehicle through more "
                                    "orientations", samples=len(m))
    res = FitResult(False, samples=len(m))
    c, r = fit_sphere(m)
    res.sphere = {"offset_mG": [round(float(x), 3) for x in c], "radius_mG": _num(r, 3)}
    cov_sphere = coverage_pct(m - c)
    if not math.isfinite(r) or r <= 0:
        res.reason = "no sphere fits the samples"
        res.coverage_pct = cov_sphere
    else:
        res = _ellipsoid_stage(m, c, r, res, cov_sphere, limits)
    res.fit_ms = (time.perf_counter() - t0) * 1e3
    return res


def _ellipsoid_stage(m: np.ndarray, c: np.ndarray, r: float, res: FitResult,
                     cov_sphere: float, limits: Limits) -> FitResult:
    res.coverage_pct = cov_sphere
    if cov_sphere < limits.min_coverage_pct:
        res.reason = (f"coverage too poor: {cov_sphere:.0f} % of the sphere's directions "
                      f"(< {limits.min_coverage_pct:g} %); turn the vehicle through all "
                      "orientations, not only level")
        return res
    alg = fit_ellipsoid(m, c, r)
    if alg is None:
        res.reason = "the samples do not lie on an ellipsoid (fit not positive definite)"
        return res
    b, lmat = refine(m, *alg)
    lam = np.linalg.eigvalsh(lmat)
    if not np.all(lam > 0):
        res.reason = "refined fit not positive definite"
        return res
    g = float(np.prod(lam)) ** (1.0 / 3.0)
    w = lmat / g
    strength = 1.0 / g
    cal = (m - b) @ w
    resid = np.linalg.norm(cal, axis=1) - strength
    res.offset_mG = [float(x) for x in b]
    res.soft_iron = [[float(x) for x in row] for row in w]
    res.field_mG = strength
    res.fitness_mG = float(np.sqrt(np.mean(resid ** 2)))
    res.coverage_pct = min(cov_sphere, coverage_pct(cal))
    res.reason = bounds_reason(res, limits)
    res.accepted = not res.reason
    return res


def bounds_reason(res: FitResult, limits: Limits) -> str:
    """ArduPilot-style sanity bounds on a finished fit; '' when inside them all."""
    if res.coverage_pct < limits.min_coverage_pct:
        return (f"coverage too poor: {res.coverage_pct:.0f} % of the sphere's directions "
                f"(< {limits.min_coverage_pct:g} %)")
    if not FIELD_MIN_MG <= res.field_mG <= FIELD_MAX_MG:
        return (f"field strength {res.field_mG:.0f} mG outside {FIELD_MIN_MG:g}.."
                f"{FIELD_MAX_MG:g} mG (Earth's field is 250..650 mG)")
    worst = max(abs(x) for x in res.offset_mG)
    if worst > OFFSET_MAX_MG:
        return f"offset {worst:.0f} mG beyond {OFFSET_MAX_MG:g} mG: magnetised parts too close"
    w = res.soft_iron
    diag = [w[i][i] for i in range(3)]
    off = [w[0][1], w[0][2], w[1][2]]
    if not all(DIAG_MIN <= d <= DIAG_MAX for d in diag) or \
            not all(abs(o) <= OFFDIAG_MAX for o in off):
        return (f"soft-iron matrix out of bounds (diagonal {DIAG_MIN:g}..{DIAG_MAX:g}, "
                f"off-diagonal within {OFFDIAG_MAX:g})")
    if not res.fitness_mG <= limits.max_fitness_mg:
        return (f"fitness {res.fitness_mG:.1f} mG above {limits.max_fitness_mg:g} mG: samples "
                "too noisy or the distortion changed while turning")
    return ""
