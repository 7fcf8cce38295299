"""Small errors of a gyro-integrated attitude as unknowns of the linear double-integration model.

Why: a free-moving board's position is only as good as its attitude; 1° of tilt leaks 0.17 m/s² of
gravity into the horizontal. When the attitude comes from integrating the gyro once (no
accelerometer pulling the tilt during the motion), its error ψ (navigation frame, small angles,
C_true = (I + [ψ×])·C) follows the gyro's errors exactly:

    ψ(t) = ψ0 − ∫₀ᵗ C(τ)·(δb + δM·ω(τ)) dτ

with ψ0 the initial attitude error, δb the gyro offset error and δM the scale/misalignment error
(ω_meas = (I + M)·ω + b), all in the body frame. The specific force rotated by the estimated
attitude, f, then misses ψ × f, so the position gains

    Δp(t) = ∬ ψ × f,   Δv(t) = ∫ ψ × f,

linear in (ψ0, δb, δM). These are the columns here (trapezoidal cumulative integrals of the
samples; the corrections are small, so their own discretisation error is second order). The
caller re-integrates the gyro with the corrections and re-linearises (Gauss–Newton), see
`strapdown_fit`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from .. import _core

AXES = "xyz"
# the attitude-error vector's layout: ψ0 (rad, navigation frame), the gyro offset δb (rad/s, body),
# then the δM terms (`gyro_terms`), then the offset's changes over its knots' intervals (3 each)
PSI0, GYRO_OFFSET = slice(0, 3), slice(3, 6)
GYRO_TERMS_START = 6


def rotate(C: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C[n] @ v[n] for stacks of 3×3 matrices and 3-vectors (in the Rust core: numpy's stacked
    matmul costs 6× more on a recording's 10⁵ samples)."""
    return _core.rotate_vectors(np.ascontiguousarray(C, dtype=float), np.ascontiguousarray(v, dtype=float))


def gyro_terms(misalignment: bool) -> list[tuple[int, int]]:
    """(body axis i, rate axis j) of each estimated δM element: δω_i = δM_ij·ω_j; all nine with
    `misalignment`, else the diagonal (scale errors)."""
    return [(i, j) for i in range(3) for j in range(3) if misalignment or i == j]


def gyro_calibration(x: np.ndarray, terms: list[tuple[int, int]], knots: np.ndarray | None, t0: float,
                     offset: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The gyro calibration an attitude-error vector x holds (ψ0, the offset, the δM `terms`, the
    offset's changes over the `knots`' intervals, …) as the Rust core applies it: the offset's knot
    times (s; t0 alone when it is constant) and values there (rad/s: `offset` plus the changes so
    far; piecewise linear between), and M (3 × 3)."""
    M = np.zeros((3, 3))
    for k, (i, j) in enumerate(terms):
        M[i, j] = x[GYRO_TERMS_START + k]
    if knots is None:
        return np.array([t0]), np.asarray(offset, dtype=float)[None, :], M
    n = GYRO_TERMS_START + len(terms)
    changes = np.cumsum(np.asarray(x[n:n + 3 * (len(knots) - 1)], dtype=float).reshape(-1, 3), axis=0)
    return knots, offset + np.vstack([np.zeros(3), changes]), M


@dataclass
class Compass:
    """The magnetometer as heading equations: `field` (N, 3) µT body frame, `hard_iron` (µT) the
    current estimate removed from it, equations at sample indices `samples` (undisturbed, about
    two a second), each with std `heading_sigma_rad` as an angle; magnetic north `declination_rad`
    east of the navigation frame's north (the site's declination, or for a local frame such as a
    floor plan, wherever its y axis points). Unknowns: the hard iron's correction and a correction
    of the declination."""

    field: np.ndarray
    samples: np.ndarray
    hard_iron: np.ndarray
    heading_sigma_rad: float
    declination_rad: float = 0.0

    @property
    def magnetic_east(self) -> np.ndarray:
        d = self.declination_rad
        return np.array([np.cos(d), -np.sin(d), 0.0])

    @property
    def magnetic_north(self) -> np.ndarray:
        d = self.declination_rad
        return np.array([np.sin(d), np.cos(d), 0.0])

    def misfit(self, rotation: np.ndarray) -> float:
        """Σ (east component / its std)² for an attitude: the compass part of the cost."""
        k = self.samples
        field = rotate(rotation[k], self.field[k] - self.hard_iron)
        sigma = self.heading_sigma_rad * np.linalg.norm(field[:, :2], axis=1)
        return float(np.sum((field @ self.magnetic_east / sigma) ** 2))


def offset_knots(t: np.ndarray, fix_times: np.ndarray, spacing_s: float, most: int) -> np.ndarray | None:
    """Knots for a wandering gyro offset: the start, fix times at least `spacing_s` apart, the end;
    at most `most` (wider spacing for long recordings). None when only the two ends remain."""
    spacing = max(spacing_s, (t[-1] - t[0]) / max(most - 1, 1))
    knots = [t[0]]
    for f in np.sort(fix_times):
        if f - knots[-1] >= spacing and t[-1] - f >= spacing / 2:
            knots.append(float(f))
    knots.append(t[-1])
    return np.array(knots) if len(knots) > 2 else None


def cumulative(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Trapezoidal ∫₀ᵗ x (N, 3), starting at 0."""
    out = np.empty_like(x)
    out[0] = 0.0
    np.cumsum((x[1:] + x[:-1]) * (0.5 * np.diff(t))[:, None], axis=0, out=out[1:])
    return out


@dataclass
class AttitudeErrors:
    """The unknowns (ψ0, δb, δM) of a gyro-integrated attitude and their effect on the position.

    `rotation` (N, 3, 3) body → navigation, `specific_force` (N, 3) navigation frame (calibrated),
    `rate` (N, 3) body angular rate (rad/s), at times `t`. `misalignment`: all nine elements of δM
    (else its diagonal, the scale errors, only). `compass`: the magnetometer as heading equations
    too, with a hard-iron correction as three more unknowns (`Compass`)."""

    t: np.ndarray
    rotation: np.ndarray
    specific_force: np.ndarray
    rate: np.ndarray
    misalignment: bool = True
    compass: Compass | None = None
    offset_knots: np.ndarray | None = None  # s; the offset may change linearly between these (ramps: kind 3)
    # ψ per unknown at the compass samples, kept by the pass over the recording that `columns` makes
    # (the compass equations need the same integrals: one pass, not two)
    _compass_psi: np.ndarray | None = field(default=None, init=False, repr=False)  # (C(m − h) × e)·ψ

    @property
    def gyro_terms(self) -> list[tuple[int, int]]:
        return gyro_terms(self.misalignment)

    @property
    def n_changes(self) -> int:
        return 0 if self.offset_knots is None else len(self.offset_knots) - 1

    @property
    def n_attitude(self) -> int:
        """Unknowns that move the attitude (the hard iron, if any, follows them)."""
        return 6 + len(self.gyro_terms) + 3 * self.n_changes

    @property
    def names(self) -> list[str]:
        return ([f"attitude0_{a}" for a in AXES] + [f"gyro_offset_{a}" for a in AXES]
                + [f"gyro_scale_{AXES[i]}" if i == j else f"gyro_misalignment_{AXES[i]}{AXES[j]}"
                   for i, j in self.gyro_terms]
                + [f"gyro_offset_change{k}_{a}" for k in range(1, self.n_changes + 1) for a in AXES]
                + ([f"hard_iron_{a}" for a in AXES] + ["declination_correction"] if self.compass else []))

    @property
    def units(self) -> list[str]:
        return (["rad"] * 3 + ["rad/s"] * 3 + ["1"] * len(self.gyro_terms) + ["rad/s"] * 3 * self.n_changes
                + (["uT"] * 3 + ["rad"] if self.compass else []))

    @property
    def descriptions(self) -> list[str]:
        return ([f"initial attitude error about navigation {a} (small angle)" for a in AXES]
                + [f"gyroscope offset correction, body {a}" for a in AXES]
                + [f"gyroscope scale factor error, body {AXES[i]}" if i == j else
                   f"gyroscope cross-axis sensitivity of body {AXES[i]} to rate about {AXES[j]}"
                   for i, j in self.gyro_terms]
                + [f"gyroscope offset change from knot {k - 1} to {k}, body {a}" for k in range(1, self.n_changes + 1)
                   for a in AXES]
                + ([f"magnetometer hard iron, body {a}" for a in AXES]
                   + ["magnetic north's direction: correction of the declination (east positive)"]
                   if self.compass else []))

    def _bases(self) -> list[tuple[int, int, int, float, float]]:
        """The unknowns moving the attitude, in column order, as the Rust kernel takes them:
        (kind, axis, rate axis, ramp start, ramp end); kinds 0 initial, 1 offset, 2 rate, 3 ramp."""
        out = [(0, a, 0, 0.0, 0.0) for a in range(3)] + [(1, i, 0, 0.0, 0.0) for i in range(3)]
        out += [(2, i, j, 0.0, 0.0) for i, j in self.gyro_terms]
        if self.offset_knots is not None:
            out += [(3, i, 0, float(a), float(b)) for a, b in pairwise(self.offset_knots) for i in range(3)]
        return out

    def _at(self, times: np.ndarray, compass: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity per unit of each unknown moving the attitude at sorted `times`:
        (n, 3, n_attitude) each. One pass of the Rust kernel over the recording, which also keeps ψ
        at the compass samples for `equations` (unless `compass` is False)."""
        c = self.compass if compass else None
        keep = c is not None
        samples = c.samples.tolist() if c is not None else []
        # a compass equation takes ψ along C(m − h) × e only: the kernel projects it
        directions = np.ascontiguousarray(np.cross(self._compass_field(), c.magnetic_east)) if c is not None else None
        P, V, psi = _core.attitude_error_columns(
            self.t, np.ascontiguousarray(self.rotation), np.ascontiguousarray(self.specific_force),
            np.ascontiguousarray(self.rate), self._bases(), np.ascontiguousarray(times, dtype=float), samples,
            directions)
        if keep:
            self._compass_psi = psi[:, 0, :]
        return P, V

    def _compass_field(self) -> np.ndarray:
        """The field at the compass samples in the navigation frame, hard iron removed: C(m − h)."""
        c = self.compass
        assert c is not None  # asked only with a compass
        return rotate(self.rotation[c.samples], c.field[c.samples] - c.hard_iron)

    def columns(self, t: np.ndarray, axis: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Design columns (rows, p) for equations at times `t` on navigation `axis`, position rows
        or (where `velocity`) velocity rows."""
        times, inverse = np.unique(np.asarray(t, dtype=float), return_inverse=True)
        P, V = self._at(times)
        axis, velocity = np.asarray(axis, dtype=int), np.asarray(velocity, dtype=bool)
        # filled in place (a path's σ asks 10⁴–10⁵ rows × hundreds of unknowns); the hard iron, if
        # any, moves no position: only the compass equations see it
        out = np.zeros((len(inverse), len(self.names)))
        out[:, :self.n_attitude] = P[inverse, axis]
        if velocity.any():
            out[velocity, :self.n_attitude] = V[inverse[velocity], axis[velocity]]
        return out

    def position_columns(self, t: np.ndarray) -> np.ndarray:
        """The position columns on every navigation axis at sorted `t`: (3, len(t), unknowns)."""
        P, _ = self._at(np.asarray(t, dtype=float), compass=False)
        out = np.zeros((3, len(t), len(self.names)))
        out[:, :, :self.n_attitude] = P.transpose(1, 0, 2)
        return out

    def equations(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The compass equations (rows, p), right-hand sides, std and times; none without a compass.

        With the true attitude the field, hard iron removed, has no component along magnetic east
        e (horizontal, perpendicular to magnetic north): e·(I + [ψ×])·C·(m − h − δh) = 0, i.e.
        (C(m − h) × e)·ψ − (Cᵀe)·δh − (n·C(m − h))·δD = −e·C(m − h) with n magnetic north (the
        declination D turned by δD moves e by −n·δD), linear in the unknowns; a tilt error enters
        too, through the field's vertical component."""
        c = self.compass
        if c is None:
            return np.zeros((0, len(self.names))), np.zeros(0), np.zeros(0), np.zeros(0)
        k = c.samples
        C = self.rotation[k]
        field = self._compass_field()
        east = c.magnetic_east
        if self._compass_psi is None:
            self._at(np.zeros(0))
        assert self._compass_psi is not None  # kept by the pass above
        A = np.hstack([self._compass_psi, -np.einsum("nji,j->ni", C, east), -(field @ c.magnetic_north)[:, None]])
        horizontal = np.linalg.norm(field[:, :2], axis=1)
        return A, -field @ east, c.heading_sigma_rad * horizontal, self.t[k]

    def psi(self, x: np.ndarray) -> np.ndarray:
        """The attitude error ψ(t) (N, 3, rad) for unknowns `x`: ψ0 − ∫ C·δω with the rate error
        δω = δb + δM·ω + the offset's changes (body, rad/s), one integral for all unknowns."""
        x = np.asarray(x, dtype=float)
        # δb(t): the ramps' changes summed are piecewise linear through the knots
        knots, at_knots, M = gyro_calibration(x, self.gyro_terms, self.offset_knots, self.t[0], x[GYRO_OFFSET])
        rate = np.ascontiguousarray(self.rate, dtype=float)
        offset = rate - _core.gyro_rate_corrected(self.t, rate, np.ascontiguousarray(knots, dtype=float),
                                                  np.ascontiguousarray(at_knots))
        return x[PSI0] - cumulative(self.t, rotate(self.rotation, offset + rate @ M.T))

    def add_to(self, t: np.ndarray, x: np.ndarray, position: np.ndarray, velocity: np.ndarray) -> None:
        """Add the correction for unknowns `x` to (N, 3) position and velocity at the samples `t`."""
        leak = np.cross(self.psi(x), self.specific_force)
        v = cumulative(self.t, leak)
        velocity += v
        position += cumulative(self.t, v)
