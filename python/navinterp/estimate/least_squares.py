"""Small weighted linear least squares with priors, as every linear interpolation method needs it.

The unknowns x are found from fix equations H·x = y (each with its standard deviation) and, for
the parameters that have one, a Gaussian prior (the board description's nominal value and its
uncertainty). A parameter without a prior must be determined by the fixes: if the fixes leave a
combination of those undetermined (all fixes at one instant, say) that is an error naming the
parameters, never a solution made up by round-off. A parameter with a prior is reported with the
share of its information that came from the fixes, so that a user sees which values the fixes
could not determine.

`RecursiveLinear` is the same estimate, updated fix by fix ("ongoing calibration") in information
form, with a forgetting factor for old fixes; with no forgetting its last estimate is the batch one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from scipy.linalg import lapack, solve_triangular

from ..errors import NavinterpError

# Singular values of the column-scaled system below this fraction of the largest mean "not determined".
RANK_TOLERANCE = 1e-10


class UndeterminedError(NavinterpError):
    """The fixes do not determine some unknowns; `parameters` names them."""

    def __init__(self, message: str, parameters: Sequence[str]):
        super().__init__(message)
        self.parameters = list(parameters)



def _triangle(a: np.ndarray) -> np.ndarray:
    """R of the QR decomposition of `a` (Householder, Q never formed)."""
    return np.linalg.qr(a, mode="r")  # type: ignore[return-value]  # mode="r" returns R alone

@dataclass
class Prior:
    """Gaussian prior per parameter: `mean`, `sigma` (inf = no prior: the fixes must determine it)."""

    mean: np.ndarray
    sigma: np.ndarray

    def __post_init__(self) -> None:
        self.mean = np.asarray(self.mean, dtype=float)
        self.sigma = np.asarray(self.sigma, dtype=float)
        if self.mean.shape != self.sigma.shape or np.any(self.sigma <= 0):
            raise ValueError("prior mean and sigma must have the same shape and sigma > 0")

    @property
    def has(self) -> np.ndarray:
        """True for each parameter with a prior (a finite σ)."""
        return np.isfinite(self.sigma)


@dataclass
class LinearFit:
    x: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray  # y − H·x, per equation
    information_from_fixes: np.ndarray  # 1 − posterior var / prior var (1 where no prior)
    chi2: float
    dof: int


@dataclass
class Reduced:
    """The fix equations reduced to a square triangle: R·diag(1/scale) of QR([H·W | y·W]) with the
    columns scaled to unit norm first; ‖R·x̃ − r_y‖ differs from ‖W(H·x − y)‖ by a constant only,
    so that a problem re-solved with other priors (a damped Levenberg–Marquardt trial) need not
    factor its thousands of rows again."""

    R: np.ndarray  # (≤ p + 1, p) triangle of the scaled columns
    r_y: np.ndarray  # its right-hand side
    scale: np.ndarray  # (p,) the columns' norms before scaling (1 where a column is zero)

    @classmethod
    def of(cls, Hw: np.ndarray, yw: np.ndarray) -> Reduced:
        scale = np.linalg.norm(Hw, axis=0)
        scale = np.where(scale > 0, scale, 1.0)
        rows = np.column_stack([Hw / scale, yw])
        if rows.shape[0] > rows.shape[1]:  # Householder QR, the triangle only: the rows' information
            rows = _triangle(rows)
        return cls(rows[:, :-1], rows[:, -1], scale)


def fold_rows(A: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Many weighted equations A·x = y (rows in time order) as at most p + 1 rows (T, t) with
    ‖T·x − t‖ = ‖A·x − y‖ for every x: the triangle of a Householder QR of [A | y]. Columns that
    start late (zero in the early rows: a wandering offset's change from its knot on) join the
    factorisation only from the chunk of rows where they start, so a staircase of them costs part
    of one QR of all rows by all columns (3600 × 200: 11 ms instead of 17). T's columns are A's."""
    m, p = A.shape
    if m <= p + 1:
        return A, y
    nonzero = A != 0
    first = np.where(nonzero.any(axis=0), nonzero.argmax(axis=0), m)  # a column's first row in use
    order = np.argsort(first, kind="stable")
    bounds = np.linspace(0, m, min(8, max(1, m // 400)) + 1).astype(int)  # ~400+ rows per QR: LAPACK's pace
    tri = np.zeros((0, 1))  # the triangle so far of [A's columns in use (in `order`) | y]
    for lo, hi in pairwise(bounds):
        active = int(np.searchsorted(first[order], hi))
        grown = np.zeros((len(tri), active + 1))
        grown[:, :tri.shape[1] - 1], grown[:, -1] = tri[:, :-1], tri[:, -1]
        rows = np.vstack([grown, np.column_stack([A[lo:hi, order[:active]], y[lo:hi]])])
        tri = _triangle(rows) if len(rows) > active + 1 else rows
    T = np.zeros((len(tri), p))
    T[:, order[:tri.shape[1] - 1]] = tri[:, :-1]
    return T, tri[:, -1]


def solve(H: np.ndarray, y: np.ndarray, sigma: np.ndarray, prior: Prior, names: Sequence[str],
          check: bool = True, reduced: Reduced | None = None, covariance: bool = True) -> LinearFit:
    """Minimise Σ((H·x − y)/σ)² + Σ_prior((x − μ)/σ_p)². Columns are scaled to unit norm before the
    SVD so that parameters of different units (m, m/s, 1, m/s²) are judged alike; many equations
    are first reduced to their triangle (`Reduced`: pass one to re-solve with other priors).
    `check=False` skips the check that the fixes alone determine the unknowns without a prior (a
    caller that re-solves one geometry with other priors has had it done once); `covariance=False`
    (an iterating caller's trial: x and the cost only) solves by QR instead of the SVD, leaving
    `covariance` and `information_from_fixes` NaN, and falls back to the SVD when the triangle is
    near singular."""
    H = np.asarray(H, dtype=float)
    y = np.asarray(y, dtype=float)
    w = 1.0 / np.asarray(sigma, dtype=float)
    p = H.shape[1]
    has = prior.has
    if reduced is None:
        reduced = Reduced.of(H * w[:, None], y * w)
    # the triangle in the original column units again, then the prior rows under it
    P = np.eye(p)[has] / prior.sigma[has, None]
    A = np.vstack([reduced.R * reduced.scale, P])
    b = np.concatenate([reduced.r_y, prior.mean[has] / prior.sigma[has]])
    norms = np.linalg.norm(A, axis=0)
    if np.any(norms == 0):
        missing = [names[i] for i in np.flatnonzero(norms == 0).tolist()]
        raise UndeterminedError(f"no fix constrains {', '.join(missing)}", missing)
    if check:
        _check_determined(H * w[:, None], ~has, names)
    As = A / norms
    if not covariance and As.shape[0] >= p:
        r, qtb = _triangle_with_priors(reduced, prior, norms, As, b)
        d = np.abs(np.diag(r))
        if d.min() > 1e-10 * d.max():
            x = solve_triangular(r, qtb) / norms  # well conditioned here
            residuals = y - H @ x
            chi2 = float(np.sum((residuals * w) ** 2) + np.sum(((x - prior.mean)[has] / prior.sigma[has]) ** 2))
            nan = np.full(p, np.nan)
            return LinearFit(x, np.full((p, p), np.nan), residuals, nan, chi2, int(len(y) + has.sum() - p))
    u, s, vt = np.linalg.svd(As, full_matrices=False)
    if s[-1] < 1e-15 * s[0]:  # beyond what float64 can resolve, priors or not
        null = vt[-1]
        involved = [names[i] for i in np.argsort(-np.abs(null)) if abs(null[i]) > 0.1]
        raise UndeterminedError("the fixes and priors together do not determine " + ", ".join(involved), involved)
    z = vt.T @ ((u.T @ b) / s)
    x = z / norms
    cov = (vt.T / s**2) @ vt / np.outer(norms, norms)
    residuals = y - H @ x
    info = np.ones(p)
    info[has] = 1.0 - np.diag(cov)[has] / prior.sigma[has] ** 2
    chi2 = float(np.sum((residuals * w) ** 2) + np.sum(((x - prior.mean)[has] / prior.sigma[has]) ** 2))
    return LinearFit(x, cov, residuals, np.clip(info, 0.0, 1.0), chi2, int(len(y) + has.sum() - p))


def _triangle_with_priors(reduced: Reduced, prior: Prior, norms: np.ndarray, As: np.ndarray,
                          b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R and Qᵀb of the QR of [As | b] (the equations' triangle over the prior rows, columns
    scaled by `norms`), Q never formed. When the equations are a full triangle, the prior rows
    are a diagonal under it, and LAPACK's triangular-pentagonal QR (dtpqrt) combines the two
    without treating either as dense: 5–7× faster than a QR of the stack for 150–400 unknowns."""
    p = len(norms)
    if reduced.R.shape != (p + 1, p):
        rb = _triangle(np.column_stack([As, b]))
        return rb[:p, :p], rb[:p, p]
    has = prior.has
    inverse_sigma = np.zeros(p)
    inverse_sigma[has] = 1.0 / prior.sigma[has]
    top = np.column_stack([reduced.R * (reduced.scale / norms), reduced.r_y])  # (p + 1)², upper triangular
    below = np.zeros((p, p + 1))  # the prior rows: diagonal, with their right-hand side last
    below[np.arange(p), np.arange(p)] = inverse_sigma / norms
    below[has, p] = prior.mean[has] * inverse_sigma[has]
    rb, _, _, info = lapack.dtpqrt(p, min(8, p + 1), top, below, overwrite_a=True, overwrite_b=True)
    if info != 0:
        raise ValueError(f"dtpqrt failed (info {info})")
    return rb[:p, :p], rb[:p, p]


def _check_determined(Aw: np.ndarray, free: np.ndarray, names: Sequence[str]) -> None:
    """The parameters without a prior must be determined by the fix equations alone (given the
    others): their columns must be independent. Judged on those columns only, scaled to unit norm,
    so that huge, well-determined columns (a 37-hour τ²) cannot hide a degenerate geometry, and a
    prior-held parameter's collinearity (the vertical scale of a level walk) is not mistaken for one."""
    if not free.any():
        return
    idx = np.flatnonzero(free)
    F = Aw[:, idx]
    norms = np.linalg.norm(F, axis=0)
    if np.any(norms == 0):
        missing = [names[int(idx[i])] for i in np.flatnonzero(norms == 0)]
        raise UndeterminedError(f"no fix constrains {', '.join(missing)}", missing)
    if F.shape[0] < F.shape[1]:
        raise UndeterminedError(f"{F.shape[0]} fix equations for {F.shape[1]} unknowns without a prior "
                                f"({', '.join(names[int(i)] for i in idx)})", [names[int(i)] for i in idx])
    _, s, vt = np.linalg.svd(F / norms, full_matrices=False)
    if s[-1] < RANK_TOLERANCE * s[0]:
        null = vt[-1]
        involved = [names[idx[i]] for i in np.argsort(-np.abs(null)) if abs(null[i]) > 0.1]
        raise UndeterminedError(
            "the fixes do not determine " + ", ".join(involved) + " (the fix geometry leaves a combination of "
            "them free: fixes at too few distinct times or on too few axes)", involved)


class RecursiveLinear:
    """The same estimate fix by fix, in information form: Λ ← λ·(Λ − Λ_prior) + Λ_prior + HᵀWH.

    The forgetting factor λ (0 < λ ≤ 1) discounts old fixes so that a calibration that drifts is
    followed; the prior is never forgotten. `estimate()` is None until the fixes so far determine
    every parameter without a prior."""

    def __init__(self, prior: Prior, names: Sequence[str], forgetting: float = 1.0):
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f"forgetting factor must be in (0, 1], got {forgetting}")
        self.names = list(names)
        self.forgetting = float(forgetting)
        has = prior.has
        self.prior_info = np.diag(np.where(has, 1.0 / np.where(has, prior.sigma, 1.0) ** 2, 0.0))
        self.prior_eta = np.where(has, prior.mean / np.where(has, prior.sigma, 1.0) ** 2, 0.0)
        self.data_info = np.zeros_like(self.prior_info)
        self.data_eta = np.zeros_like(self.prior_eta)

    def update(self, H: np.ndarray, y: np.ndarray, sigma: np.ndarray) -> None:
        """Add equations H·x = y with standard deviations `sigma` (y's units), after forgetting
        the older ones' information by the forgetting factor."""
        w2 = 1.0 / np.asarray(sigma, dtype=float) ** 2
        H = np.atleast_2d(np.asarray(H, dtype=float))
        self.data_info = self.forgetting * self.data_info + (H.T * w2) @ H
        self.data_eta = self.forgetting * self.data_eta + (H.T * w2) @ np.atleast_1d(y)

    def estimate(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(x, covariance) from the equations so far and the prior; None while they do not yet
        determine every parameter."""
        info = self.data_info + self.prior_info
        scale = np.sqrt(np.maximum(np.diag(info), 1e-300))
        scaled = info / np.outer(scale, scale)
        s = np.linalg.svd(scaled, compute_uv=False)
        if s[-1] < 1e-13 * s[0]:  # normal equations square the condition number
            return None
        cov = np.linalg.inv(scaled) / np.outer(scale, scale)
        return cov @ (self.data_eta + self.prior_eta), cov
