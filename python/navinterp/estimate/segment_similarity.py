"""Bounded per-segment rotate-and-scale: the correction that carries a dead-reckoned track onto the
fixes segment by segment without blowing up where a segment's geometry cannot tell its rotation and
scale.

A segment k between fixes F_k, F_{k+1} has the dead-reckoned displacement zD (complex: x + iy), the
fixes' chord zF and the dead-reckoned path length L. Its similarity z (scale |z|, rotation arg z) is
exactly zF / zD, which is ill-conditioned when |zD| is small against L (the mover went out and came
back: a misfit of a few decimetres turns into a scale of 10) or when zD is nearly perpendicular to
the chord (a 90° rotation that a gyro drifting a degree a minute cannot have made). So:

1. *determined* segments: |zD| ≥ `min_closure` · L, and — second pass — their rotation within
   `max_turn_rad` and their scale within a factor `max_scale_ratio` of the prior from the other
   segments (below). Their z is the ridge estimate between the data and the prior,
   z = (conj(zD)·zF/σ² + z_p/τ²) / (|zD|²/σ² + 1/τ²), σ² the chord's variance (two fixes and the
   dead reckoning's own noise, `dr_noise` · L), τ = `prior_sigma` · |z_p|;
2. the others take the prior alone, z = z_p;
3. on every segment, what is left, zF − z·zD, is spread linearly in time (tagtools `fit_tracks`),
   so the path ends on each fix.

The prior z_p of a segment: scale = the median scale of the determined segments (the step model's
coefficient for this walker, calibrated from the fixes: speed or step-length scale), rotation = the
rotation of the nearest determined segments before and after it (weighted by 1/distance in
segments; the heading's offset changes slowly, the gyro drifting). Without any determined segment,
z_p = `fallback` (1: the track as dead-reckoned, its misfit spread linearly).

The error of the result between two fixes is at most |z_p| times the dead reckoning's own error
plus the linearly spread remainder, whatever |zD| is: bounded."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DETERMINED = "rotated and scaled"
PRIOR = "prior rotation and scale, misfit spread linearly"


@dataclass
class SimilarityOptions:
    """Thresholds of the per-segment choice (units in the names)."""

    min_closure: float = 0.5  # |zD| / L below this: out and back, rotation and scale not determined
    max_turn_deg: float = 45.0  # a rotation this far from the neighbours' is not believed
    max_scale_ratio: float = 1.5  # nor a scale beyond this factor of the median
    prior_sigma: float = 0.1  # τ / |z_p|: 10 % in scale, 0.1 rad in rotation
    dr_noise: float = 0.05  # dead-reckoning noise per metre travelled (m/m), in σ of the chord


@dataclass
class SegmentFit:
    """Per segment: the similarity z, the prior z_p, the choice (DETERMINED / PRIOR) and why."""

    z: np.ndarray
    prior: np.ndarray
    choice: list[str]
    why: list[str]


def _rotation_prior(z: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Unit rotation per segment from the two nearest determined segments on either side (not
    itself), weighted by 1 / distance in segments."""
    n = len(z)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return np.ones(n, complex)
    unit = z[idx] / np.abs(z[idx])
    k = np.arange(n)
    lo = np.searchsorted(idx, k, side="left")  # idx[lo - 1] < k
    hi = np.searchsorted(idx, k, side="right")  # idx[hi] > k
    total = np.zeros(n, complex)
    for pos in (lo - 1, lo - 2, hi, hi + 1):
        valid = (pos >= 0) & (pos < idx.size)
        j = np.clip(pos, 0, idx.size - 1)
        w = np.where(valid, 1.0 / np.maximum(np.abs(idx[j] - k), 1), 0.0)
        total += w * unit[j]
    nearest = unit[np.clip(lo, 0, idx.size - 1)]
    return np.where(np.abs(total) > 1e-12, total / np.where(np.abs(total) > 1e-12, np.abs(total), 1.0), nearest)


def fit_segments(zD: np.ndarray, zF: np.ndarray, length: np.ndarray, chord_sigma_m: np.ndarray,
                 options: SimilarityOptions | None = None, fallback: complex = 1.0) -> SegmentFit:
    """The bounded similarity of each segment (module docstring)."""
    o = options or SimilarityOptions()
    n = len(zD)
    closure = np.abs(zD) / np.maximum(length, 1e-12)
    raw = np.where(np.abs(zD) > 0, zF / np.where(np.abs(zD) > 0, zD, 1.0), 0.0)
    ok = (closure >= o.min_closure) & (np.abs(zD) > 0) & (np.abs(raw) > 0)
    why = [("" if g else f"displacement short of the path walked, |D|/L = {c:.2f} < {o.min_closure:g} (out and back, "
            "or round corners)") for c, g in zip(closure, ok, strict=True)]
    max_turn = np.radians(o.max_turn_deg)
    while True:  # drop the least plausible segment, one at a time, until the rest agree with their priors
        scale = float(np.median(np.abs(raw[ok]))) if ok.any() else abs(fallback)
        rot = _rotation_prior(raw, ok) if ok.any() else np.full(n, fallback / abs(fallback))
        prior = scale * rot
        turn = np.abs(np.angle(raw / np.where(prior != 0, prior, 1.0)))
        ratio = np.abs(raw) / scale
        badness = np.maximum(turn / max_turn, np.abs(np.log(np.maximum(ratio, 1e-12))) / np.log(o.max_scale_ratio))
        badness[~ok] = 0.0
        if ok.sum() <= 1 or badness.max() <= 1.0:
            break
        k = int(np.argmax(badness))
        why[k] = (f"rotation {np.degrees(turn[k]):.0f}° from its neighbours' (> {o.max_turn_deg:g}°)"
                  if turn[k] > max_turn else f"scale {ratio[k]:.2f} × the median (beyond {o.max_scale_ratio:g}×)")
        ok[k] = False
    if not ok.any():
        prior = np.full(n, complex(fallback))
    var = chord_sigma_m**2 + (o.dr_noise * length) ** 2
    tau2 = (o.prior_sigma * np.abs(prior)) ** 2
    ridge = (np.conj(zD) * zF / var + prior / tau2) / (np.abs(zD) ** 2 / var + 1 / tau2)
    z = np.where(ok, ridge, prior)
    choice = [DETERMINED if g else PRIOR for g in ok]
    return SegmentFit(z, prior, choice, why)


def fit_knots(zD: np.ndarray, zF: np.ndarray, zB: np.ndarray, length: np.ndarray, chord_sigma_m: np.ndarray,
              fit: SegmentFit, options: SimilarityOptions | None = None) -> np.ndarray:
    """A similarity continuous along the path: one knot z_j per fix, interpolated linearly in the
    distance walked between two fixes, z(s) = (1 − w)·z_k + w·z_(k+1) (w the fraction of segment k's
    path walked). A gyro's heading offset drifts, a walker's step length changes with the gait, both
    smoothly: the piecewise-constant similarity jumps at every fix instead, and between two fixes it
    serves the far end as well as the near one. Segment k then predicts z_k·(zD_k − zB_k) + z_(k+1)·zB_k,
    zB_k = Σ w·dD over its samples (the dead-reckoned increments weighted by their w). The knots: least
    squares over the determined segments' chords (σ as in `fit_segments`) and a prior per knot — the
    piecewise fit's z of the segments either side of it, averaged (at the first and last fix
    extrapolated linearly from the two end segments), τ = `prior_sigma` × its size. A segment
    that does not determine its similarity gives no row (its knots come from the neighbours and the
    prior). Returns the knots (n_fixes,)."""
    o = options or SimilarityOptions()
    m = len(zD)
    # each knot's prior: the piecewise fit's similarities (those of its middles) interpolated to the
    # fix, extrapolated at the ends. Not the segments' priors: the knots have one degree of freedom more
    # than there are segments (alternate knots up and down, every chord unchanged), which their prior
    # settles; the neighbours' rotations at an end segment are a segment's drift off
    prior = np.empty(m + 1, complex)
    prior[1:-1] = 0.5 * (fit.z[:-1] + fit.z[1:])
    if m >= 2:
        prior[0], prior[-1] = 1.5 * fit.z[0] - 0.5 * fit.z[1], 1.5 * fit.z[-1] - 0.5 * fit.z[-2]
    else:
        prior[0] = prior[-1] = fit.z[0]
    sigma = np.sqrt(chord_sigma_m**2 + (o.dr_noise * length) ** 2)
    det = np.flatnonzero([c == DETERMINED for c in fit.choice])
    rows = np.zeros((len(det) + m + 1, m + 1), complex)
    rhs = np.zeros(len(det) + m + 1, complex)
    for r, k in enumerate(det):
        rows[r, k], rows[r, k + 1] = (zD[k] - zB[k]) / sigma[k], zB[k] / sigma[k]
        rhs[r] = zF[k] / sigma[k]
    tau = o.prior_sigma * np.maximum(np.abs(prior), 1e-12)
    rows[len(det):, :] = np.diag(1.0 / tau)
    rhs[len(det):] = prior / tau
    return np.linalg.lstsq(rows, rhs, rcond=None)[0]


def describe(fit: SegmentFit, ft: np.ndarray) -> str:
    """The per-segment choice as a note: how many were rotated and scaled, and which were not and why."""
    n = len(fit.choice)
    rest = [k for k in range(n) if fit.choice[k] != DETERMINED]
    text = f"{n - len(rest)} of {n} segments rotated and scaled (toward the neighbours' prior)"
    if rest:
        text += f"; {len(rest)} with the prior rotation and scale and the misfit spread linearly: " + "; ".join(
            f"{ft[k]:.1f}–{ft[k + 1]:.1f} s ({fit.why[k]})" for k in rest)
    return text
