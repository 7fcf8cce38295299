"""Accelerometer multi-position static calibration against |g|.

Model (body frame): f = K (a - b), |f| = g at rest, with b the offsets (unit of the readings) and K
lower triangular: its diagonal is the scale (m/s² per reading unit) and the three entries below it
the misalignment (cross-axis) terms. A rotation of K cannot be seen from norms; the triangular form
fixes the x axis and the x-y plane to the sensor's. With fewer than 10 orientations only offsets and
scales (6 unknowns) are fitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import NavinterpError
from ..units import STANDARD_GRAVITY
from . import sphere

MIN_AXIS_SPAN = 1.0  # each axis must see gravity from about +g/2 to -g/2 (in units of g)


@dataclass
class StaticSegment:
    start: int
    stop: int  # exclusive
    mean: np.ndarray
    stderr: np.ndarray
    source: str = ""


@dataclass
class AccelerometerCalibration:
    offset: np.ndarray  # b (3,), unit of the readings
    offset_stderr: np.ndarray
    matrix: np.ndarray  # K (3, 3), lower triangular, m/s² per reading unit
    matrix_stderr: np.ndarray
    gravity: float  # m/s² used as |f|
    residual_rms: float  # m/s², rms of |f| - g over the orientations
    n_orientations: int
    misalignment: bool
    sources: list[str] = field(default_factory=list)

    @property
    def scale(self) -> np.ndarray:
        return np.diag(self.matrix).copy()

    @property
    def scale_stderr(self) -> np.ndarray:
        return np.diag(self.matrix_stderr).copy()

    def apply(self, a: np.ndarray) -> np.ndarray:
        """Specific force in m/s², body frame."""
        return (np.asarray(a, dtype=np.float64) - self.offset) @ self.matrix.T


def static_segments(a: np.ndarray, sample_rate: float, window_s: float = 1.0, min_duration_s: float = 2.0,
                    threshold: float | None = None, source: str = "data") -> list[StaticSegment]:
    """Intervals where the sensor rests: the moving standard deviation (per axis, largest of the
    three) stays below `threshold` (default: 3 × its 5th percentile, the noise floor). Segment
    standard errors use batch means of one window each, so correlated noise widens them."""
    a = np.asarray(a, dtype=np.float64)
    w = max(2, round(window_s * sample_rate))
    if len(a) < w:
        raise NavinterpError(f"{source}: {len(a)} samples, shorter than one {window_s} s window")
    c = a - a.mean(axis=0)
    s1 = np.vstack([np.zeros((1, 3)), np.cumsum(c, axis=0)])
    s2 = np.vstack([np.zeros((1, 3)), np.cumsum(c * c, axis=0)])
    mu = (s1[w:] - s1[:-w]) / w
    sd = np.sqrt(np.maximum((s2[w:] - s2[:-w]) / w - mu**2, 0)).max(axis=1)
    thr = 3 * np.percentile(sd, 5) if threshold is None else threshold
    quiet = np.zeros(len(a), dtype=bool)
    for i in np.flatnonzero(sd <= thr):  # a window is quiet: all its samples are
        quiet[i:i + w] = True
    edges = np.flatnonzero(np.diff(np.concatenate([[0], quiet.astype(np.int8), [0]])))
    out = []
    for s, e in zip(edges[::2], edges[1::2], strict=True):
        if (e - s) / sample_rate < min_duration_s:
            continue
        seg = a[s:e]
        nb = max(2, (e - s) // w)
        m = (e - s) // nb
        bm = seg[: nb * m].reshape(nb, m, 3).mean(axis=1)
        out.append(StaticSegment(int(s), int(e), seg.mean(axis=0), bm.std(axis=0, ddof=1) / np.sqrt(nb), source))
    return out


def calibrate(segments: list[StaticSegment], gravity: float = STANDARD_GRAVITY,
              misalignment: bool | None = None) -> AccelerometerCalibration:
    """Offsets, scales (and misalignment with >= 10 orientations) from static orientations.

    Residuals are weighted by each orientation's standard error; the covariance is (JᵀWJ)⁻¹,
    inflated by the reduced χ² when the model fits worse than the noise says."""
    names = sorted({s.source for s in segments})
    where = ", ".join(names) or "no data"
    n = len(segments)
    if misalignment is None:
        misalignment = n >= 10
    n_par = 9 if misalignment else 6
    if n < n_par:
        raise NavinterpError(
            f"{where}: {n} static orientations; calibrating offsets and scales"
            f"{' and misalignment' if misalignment else ''} needs at least {n_par} "
            f"(better {n_par + 2}), each axis pointing up and down")
    means = np.array([s.mean for s in segments])
    se = np.array([s.stderr for s in segments])
    # Start: axis-aligned ellipsoid through the means (linear), then offsets/scales from it.
    c = means.mean(axis=0)
    half = np.maximum(np.ptp(means, axis=0) / 2, 1e-12)
    u = (means - c) / half
    D = np.column_stack([u**2, 2 * u])
    if np.linalg.matrix_rank(D) < 6:
        raise NavinterpError(f"{where}: the {n} orientations are degenerate (too few distinct directions)")
    v = np.linalg.lstsq(D, np.ones(n), rcond=None)[0]
    if np.any(v[:3] <= 0):
        span0 = np.ptp(u, axis=0)
        raise NavinterpError(f"{where}: the orientations do not excite all axes (an axis-aligned ellipsoid "
                             f"does not fit; normalised spans {np.round(span0, 2).tolist()})")
    ctr = -v[3:] / v[:3]
    r2 = 1 + np.sum(v[:3] * ctr**2)
    b0 = c + ctr * half
    k0 = gravity * np.sqrt(v[:3] / r2) / half
    f0 = (means - b0) * k0 / gravity  # approx. gravity direction per orientation, in g
    span = f0.max(axis=0) - f0.min(axis=0)
    if np.any(span < MIN_AXIS_SPAN):
        detail = ", ".join(f"{ax} {f0[:, i].min():+.2f}..{f0[:, i].max():+.2f} g"
                           for i, ax in enumerate("xyz"))
        raise NavinterpError(f"{where}: the orientations do not excite all axes: gravity along {detail}; "
                             f"each axis needs a span of at least {MIN_AXIS_SPAN:g} g (point it up and down)")
    # |K(m - b)| residual; σ of one orientation's residual ≈ |K σ_m| projected, use the largest axis.
    sig = np.sqrt(np.sum((se * k0) ** 2 * f0**2, axis=1)) / np.maximum(np.linalg.norm(f0, axis=1), 1e-12)
    sig = np.maximum(sig, 1e-12 * gravity)
    if misalignment:
        fit = sphere.fit(means, b0, np.diag(k0), "lower", target=gravity, sigma=sig, scale="at_least_one")
        x, cov = fit.x, fit.cov
    else:
        # Diagonal model: reuse the general fit with the off-diagonals held at zero.
        fit = _fit_diagonal(means, b0, k0, gravity, sig)
        x, cov = fit
    se_x = np.sqrt(np.diag(cov))
    K = sphere.matrix(x[3:], "lower")
    res = np.linalg.norm((means - x[:3]) @ K.T, axis=1) - gravity
    return AccelerometerCalibration(
        offset=x[:3], offset_stderr=se_x[:3], matrix=K, matrix_stderr=sphere.matrix(se_x[3:], "lower"),
        gravity=gravity, residual_rms=float(np.sqrt(np.mean(res**2))), n_orientations=n,
        misalignment=misalignment, sources=names,
    )


def _fit_diagonal(means, b0, k0, gravity, sig):
    from . import _lsq

    mean = means.mean(axis=0)
    mc = means - mean

    def fun(x):
        return (np.linalg.norm((mc - x[:3]) * x[3:], axis=1) - gravity) / sig

    def jac(x):
        d = mc - x[:3]
        u = d * x[3:]
        g = u / np.linalg.norm(u, axis=1)[:, None]
        return np.hstack([-g * x[3:], g * d]) / sig[:, None]

    f = _lsq.nonlinear(fun, jac, np.concatenate([b0 - mean, k0]), scale="at_least_one")
    x = np.concatenate([f.x[:3] + mean, f.x[3:], np.zeros(3)])
    cov = np.zeros((9, 9))
    cov[:6, :6] = f.cov
    return x, cov
