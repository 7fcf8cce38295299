"""Magnetometer hard- and soft-iron calibration from a free rotation.

Model (body frame): m = W⁻¹ h + o, |h| = B for every sample, so the readings lie on an ellipsoid.
The calibrated field is h = W (m - o); W is symmetric with det W = 1 (so h keeps the unit of m and
B is the field strength in that unit). The thesis's (max + min)/2 per axis is the hard-iron-only
case (W = I), kept as `hard_iron_minmax`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import NavinterpError
from . import _lsq, sphere

N_CELLS = 100  # equal-area cells of the coverage check
MAX_AXIS_RATIO = 3.0  # soft iron of real sensors distorts the sphere far less; more means a small cap was fitted
DEFAULT_MIN_COVERAGE = 0.4  # a level 360° turn (a band) covers about 27 %, BROAD rotation trials 48-93 %


@dataclass
class MagnetometerCalibration:
    hard_iron: np.ndarray  # o (3,), unit of the readings
    hard_iron_stderr: np.ndarray
    soft_iron: np.ndarray  # W (3, 3), symmetric, det 1
    soft_iron_stderr: np.ndarray
    field_strength: float  # B, unit of the readings
    field_strength_stderr: float
    residual_rms: float  # rms of |h| - B, unit of the readings
    coverage: float  # fraction of the sphere's equal-area cells with readings
    n_samples: int
    unit: str = ""
    sources: list[str] = field(default_factory=list)

    def apply(self, m: np.ndarray) -> np.ndarray:
        """Calibrated field h = W (m - o), same unit as m."""
        return (np.asarray(m, dtype=np.float64) - self.hard_iron) @ self.soft_iron.T


@dataclass
class HardIron:
    """(max + min)/2 per axis. `stderr` counts only the noise on the two extremes (σ/√2 from
    second differences); it cannot know how far the rotation missed the true extremes."""

    offset: np.ndarray
    stderr: np.ndarray
    n_samples: int


def fibonacci_cells(n: int = N_CELLS) -> np.ndarray:
    """n nearly equal-area cell centres on the unit sphere (golden-angle spiral)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z**2)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def sphere_coverage(directions: np.ndarray, n_cells: int = N_CELLS) -> float:
    """Fraction of equal-area cells hit by at least one of the (N, 3) direction vectors."""
    d = directions / np.linalg.norm(directions, axis=1)[:, None]
    cells = fibonacci_cells(n_cells)
    hit = np.zeros(n_cells, dtype=bool)
    for s in range(0, len(d), 50_000):
        hit[np.unique(np.argmax(d[s:s + 50_000] @ cells.T, axis=1))] = True
    return float(hit.mean())


def _check_readings(m: np.ndarray, source: str) -> np.ndarray:
    m = np.asarray(m, dtype=np.float64)
    if m.ndim != 2 or m.shape[1] != 3:
        raise NavinterpError(f"{source}: magnetometer readings must be (N, 3), got {m.shape}")
    bad = ~np.all(np.isfinite(m), axis=1)
    if bad.any():
        raise NavinterpError(f"{source}: {bad.sum()} magnetometer samples are not finite (first at {np.argmax(bad)});"
                             " remove them explicitly before calibrating")
    return m


def hard_iron_minmax(m: np.ndarray, source: str = "readings") -> HardIron:
    """The thesis's offset (eq. 4.13): (max + min) / 2 per axis over a full rotation."""
    m = _check_readings(m, source)
    if len(m) < 4:
        raise NavinterpError(f"{source}: {len(m)} magnetometer samples, need at least 4")
    noise = np.std(np.diff(m, n=2, axis=0), axis=0) / np.sqrt(6)  # second differences: smooth motion cancels
    return HardIron(0.5 * (m.max(axis=0) + m.min(axis=0)), noise / np.sqrt(2), len(m))


def algebraic_ellipsoid(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre o and symmetric L with |L (m - o)| = 1 from the general quadric by linear least squares.

    Data are centred and scaled first; the quadric xᵀAx + 2bᵀx = 1 then has its constant term
    safely away from zero. Raises when the quadric is not an ellipsoid."""
    mean = m.mean(axis=0)
    s = np.sqrt(np.mean(np.sum((m - mean) ** 2, axis=1)))
    x, y, z = ((m - mean) / s).T
    D = np.column_stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z])
    v = _lsq.linear(D, np.ones(len(m))).x
    A = np.array([[v[0], v[3], v[4]], [v[3], v[1], v[5]], [v[4], v[5], v[2]]])
    c = -np.linalg.solve(A, v[6:9])
    M = A / (1 + c @ A @ c)
    ev, evec = np.linalg.eigh(M)
    if ev[0] <= 0:
        raise NavinterpError("the readings do not lie on an ellipsoid (the fitted quadric has axes "
                             f"with eigenvalues {np.round(ev, 4).tolist()})")
    L = (evec * np.sqrt(ev)) @ evec.T / s
    return mean + s * c, L


def fit_ellipsoid(m: np.ndarray, source: str = "readings", min_coverage: float = DEFAULT_MIN_COVERAGE,
                  unit: str = "") -> MagnetometerCalibration:
    """Hard and soft iron with standard errors: algebraic quadric fit for the start, then the
    geometric least squares |L (m - o)| = 1 (9 parameters) for the answer and its covariance."""
    m = _check_readings(m, source)
    if len(m) < 50:
        raise NavinterpError(f"{source}: {len(m)} magnetometer samples; an ellipsoid fit needs at least 50 "
                             "from a rotation through many orientations")
    # Coverage about the min/max centre, before any fit that could fail on poor coverage.
    mm = hard_iron_minmax(m, source)
    coverage = sphere_coverage(m - mm.offset)
    if coverage < min_coverage:
        raise NavinterpError(
            f"{source}: the rotation covered {coverage:.0%} of the sphere of field directions "
            f"({round(coverage * N_CELLS)} of {N_CELLS} equal-area cells), a soft-iron ellipsoid fit needs "
            f"{min_coverage:.0%}; rotate the sensor through more orientations (tilt it, turn it over), or use "
            "the hard-iron-only (max + min)/2 offsets")
    try:
        o0, L0 = algebraic_ellipsoid(m)
        ev = np.linalg.eigvalsh(L0)
        if ev[-1] / ev[0] > MAX_AXIS_RATIO:
            raise NavinterpError(f"the fitted ellipsoid's axes differ by a factor {ev[-1] / ev[0]:.1f} (more than "
                                 f"{MAX_AXIS_RATIO:g} is not soft iron: the readings cover only part of it)")
        f = sphere.fit(m, o0, L0, "symmetric", target=1.0)
    except NavinterpError as e:
        raise NavinterpError(f"{source}: {e}; sphere coverage about the (max + min)/2 centre was {coverage:.0%}. "
                             "The readings do not outline an ellipsoid: was the sensor rotated?") from None
    # The same check about the fitted centre: a small cloud of readings (no rotation) looks like
    # full coverage about its own min/max centre, but covers a small cap of the fitted sphere.
    fitted_coverage = sphere_coverage((m - f.x[:3]) @ sphere.matrix(f.x[3:], "symmetric").T)
    if fitted_coverage < min_coverage:
        raise NavinterpError(
            f"{source}: the readings cover {fitted_coverage:.0%} of the fitted field sphere "
            f"({round(fitted_coverage * N_CELLS)} of {N_CELLS} equal-area cells), an ellipsoid fit needs "
            f"{min_coverage:.0%}; rotate the sensor through more orientations")
    coverage = min(coverage, fitted_coverage)

    def derived(x):
        L = sphere.matrix(x[3:], "symmetric")
        B = np.linalg.det(L) ** (-1 / 3)
        return np.concatenate([x[:3], sphere.parameters(L * B, "symmetric"), [B]])

    y, cy = _lsq.propagate(derived, f.x, f.cov)
    se = np.sqrt(np.diag(cy))
    B = float(y[9])
    return MagnetometerCalibration(
        hard_iron=y[:3], hard_iron_stderr=se[:3],
        soft_iron=sphere.matrix(y[3:9], "symmetric"), soft_iron_stderr=sphere.matrix(se[3:9], "symmetric"),
        field_strength=B, field_strength_stderr=float(se[9]),
        residual_rms=f.rms * B, coverage=coverage, n_samples=len(m), unit=unit, sources=[source],
    )
