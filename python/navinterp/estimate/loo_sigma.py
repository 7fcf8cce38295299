"""σ scaled by the errors at withheld fixes (leave-one-out): the test of σ that needs no truth.

Where a method is cross-validated — `auto`'s choice with 5 or more fixes, or a named method asked
to (`interpolate(..., cross_validate=True)`, `navinterp run --cross-validate`) — each fold's refit,
fitted without some fixes, predicts them with a σ: its model σ at their times
(`uncertainty.model_sigma`: the fit's covariance with what the model leaves out). Their
normalised errors e / √(σ² + σ_fix²) (the withheld fix's own σ counts: e is refit − fix) form a χ²
sample of one degree of freedom per fold and horizontal axis — a fold that withholds a dense span
counts once, by the mean of its z², as its errors are one gap's and not independent. When their
sum is unlikely under the model (upper tail p < `LOO_P`) the model σ was too small between the
fixes, and — from `MIN_FOLDS` folds on — the chosen solution's σ² is scaled by the k ≥ 1 that
brings the normalised errors' mean square to 1 with σ² → k·σ² (the fix σ unscaled): σ ×√k, never
below the model σ.

x and y only: the cross-validation scores the horizontal error, and the z of many fixes (a floor
plan's waypoints) is no measurement. The scale is one for the whole path: the folds test σ where
it is largest (midway between fixes, at a doubled gap). Scaling only the unmodelled process
(`uncertainty.account`'s random walks, which vanish at the fixes) was tried instead: on the thesis
walk with a 3° tilt drift it left free-double at 92 % within 3σ (the uniform scale: 100 %), as the
errors it missed are not all where that process grows; where the model σ is right near the fixes
and too small only across long gaps (dense GNSS), the uniform scale makes σ near the fixes too
large (benchmarks/README.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Fixes
from ..solution import Solution

LOO_P = 0.05  # the χ² test's level: σ is scaled when the withheld errors are this unlikely under it
AXES = (0, 1)  # x and y, the axes the cross-validation scores
# the fewest folds that scale σ: one or two refits, each with the fixes so thinned (two fixes: a
# line), say little of the full fit's σ; the test is still reported
MIN_FOLDS = 3


@dataclass(frozen=True)
class Fold:
    """One fold's refit at the fixes it withheld: their times `t` (s, the fixes' time base), the
    error refit − fix (k, 2) m and the refit's own σ there (k, 3) m, the withheld fixes' σ (k, 2) m,
    and what `model_sigma` needs of the refit (its method, kept fixes, chi2/dof/NIS)."""

    t: np.ndarray
    error: np.ndarray
    sigma: np.ndarray
    fix_sigma: np.ndarray
    method: str
    kept: Fixes
    metadata: dict


def fold(sol: Solution, fixes: Fixes, gone: np.ndarray, default_fix_sigma_m: float) -> Fold:
    """What one refit `sol` (fitted to `fixes` without those at the indices `gone`) predicts there."""
    from .uncertainty import fix_sigmas

    t = fixes.t[gone]
    at = t - float(sol.metadata.get("time_offset_s", 0.0))
    sig = np.column_stack([np.interp(at, sol.t, sol.position_sigma[:, a]) for a in range(3)])
    err = sol.position_at(t)[:, list(AXES)] - fixes.position[gone][:, list(AXES)]
    keep: dict[str, object] = {k: sol.metadata[k] for k in ("chi2", "dof", "nis_per_row") if k in sol.metadata}
    keep["fix_residuals"] = sol.residuals  # the refit's at its kept fixes (uncertainty.MISFIT_AT_FIXES)
    if sol.method == "smoother":  # its forward innovations, read before the per-sample arrays are let go
        from .uncertainty import innovation_fit

        fit = innovation_fit(sol.t, sol.fixes, sol.metadata, default_fix_sigma_m)
        if fit:
            keep["innovation_fit"] = fit
    return Fold(t, err, sig, fix_sigmas(fixes, default_fix_sigma_m)[gone][:, list(AXES)], sol.method,
                sol.fixes, keep)


@dataclass(frozen=True)
class LooCheck:
    """The χ² test of the withheld errors against the σ the refits predicted: `chi2` over `dof`
    (folds × axes), its upper tail `p`, the variance factor `scale` (k ≥ 1; 1 when the test passes
    or the folds are fewer than MIN_FOLDS) and the worst withheld fix (time s, axis, error m,
    predicted σ m, fix σ m)."""

    chi2: float
    dof: int
    p: float
    scale: float
    folds: int
    worst: tuple[float, str, float, float, float]

    def record(self) -> dict:
        return {"chi2": self.chi2, "dof": self.dof, "p": self.p, "scale": self.scale, "folds": self.folds,
                "worst": list(self.worst), "level": LOO_P}


def _factor(mean_square) -> float:
    """The k ≥ 1 with mean_square(k) = 1 (decreasing in k); 10¹² where the fixes' σ alone is
    already too small for the errors."""
    from scipy.optimize import brentq

    hi = 2.0
    while mean_square(hi) > 1.0:
        if hi > 1e12:
            return hi
        hi *= 4.0
    return float(brentq(lambda k: mean_square(k) - 1.0, 1.0, hi, xtol=1e-9, rtol=1e-6))


def check(folds: list[Fold], imu_grade: str, default_fix_sigma_m: float) -> LooCheck | None:
    """The test of `folds` (see the module's text); None when no fold has a finite error and σ."""
    from scipy.stats import chi2 as chi2_dist

    from .uncertainty import model_sigma

    e2, s2, q2, where = [], [], [], []  # per fold and axis over its fixes: squared errors, model σ², fix σ²
    for f in folds:
        sig, _ = model_sigma(f.method, imu_grade, f.t, f.sigma, f.kept, f.metadata, default_fix_sigma_m)
        for j, a in enumerate(AXES):
            ok = np.isfinite(f.error[:, j]) & np.isfinite(sig[:, a]) & np.isfinite(f.fix_sigma[:, j])
            ok &= (sig[:, a] ** 2 + f.fix_sigma[:, j] ** 2) > 0
            if ok.any():
                e2.append(f.error[ok, j] ** 2)
                s2.append(sig[ok, a] ** 2)
                q2.append(f.fix_sigma[ok, j] ** 2)
                where.append((f.t[ok], "xyz"[a], f.error[ok, j], sig[ok, a], f.fix_sigma[ok, j]))
    if not e2:
        return None

    def mean_square(k: float) -> float:  # of the normalised errors with the model σ² ×k
        return float(np.mean([np.mean(e / (k * s + q)) for e, s, q in zip(e2, s2, q2, strict=True)]))

    dof = len(e2)
    chi2 = dof * mean_square(1.0)
    p = float(chi2_dist.sf(chi2, dof))
    scale = _factor(mean_square) if p < LOO_P and chi2 > dof and len(folds) >= MIN_FOLDS else 1.0
    z = [np.abs(e) / np.sqrt(s**2 + q**2) for _, _, e, s, q in where]
    i = int(np.argmax([v.max() for v in z]))
    j = int(np.argmax(z[i]))
    t, axis, e, s, q = where[i]
    return LooCheck(chi2, dof, p, scale, len(folds), (float(t[j]), axis, float(e[j]), float(s[j]), float(q[j])))


def inflate(sol: Solution) -> None:
    """Apply the test recorded in `sol.metadata["loo_sigma"]` (`LooCheck.record`) after the model
    σ is in place: when it failed, x's and y's σ ×√scale with a warning that names the worst
    withheld fix; else a note."""
    r = sol.metadata["loo_sigma"]
    t, axis, e, s, q = r["worst"]
    test = (f"leave-one-out: χ² = {r['chi2']:.4g} over {r['dof']}, p = {r['p']:.2g}; worst: t = {t:.6g} s, {axis} "
            f"error {e:+.4g} m against σ {np.hypot(s, q):.4g} m, {abs(e) / np.hypot(s, q):.1f}σ")
    if r["p"] >= LOO_P or r["chi2"] <= r["dof"]:
        sol.notes.append(f"σ agrees with the errors at {r['folds']} withheld fixes ({test})")
        return
    if r["scale"] <= 1.0:
        sol.notes.append(f"warning: the errors at {r['folds']} withheld fixes exceed the σ their refits predicted "
                         f"({test}); σ left as it is: fewer than {MIN_FOLDS} folds say too little of the full fit")
        return
    for a in AXES:
        sol.position_sigma[:, a] *= np.sqrt(r["scale"])
    sol.notes.append(f"warning: the errors at {r['folds']} withheld fixes exceed the σ their refits predicted "
                     f"({test}): σ of x and y scaled by {np.sqrt(r['scale']):.3g} so that they match; the model "
                     "leaves out more than its σ holds")
