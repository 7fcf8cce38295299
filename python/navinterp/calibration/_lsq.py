"""Least squares with standard errors: the one place where covariances are formed.

Linear: x = argmin |A x - y|, cov = s² (AᵀA)⁻¹ with s² = |r|²/(n - p) (or the given weights).
Nonlinear: scipy's trust-region least squares with an analytic Jacobian, cov from JᵀJ at the solution.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import NavinterpError


@dataclass
class Fit:
    """Parameters, their covariance, the residuals and the degrees of freedom of a least-squares fit."""

    x: np.ndarray
    cov: np.ndarray
    residuals: np.ndarray
    dof: int

    @property
    def stderr(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.residuals**2)))


def _cov_from_jacobian(J: np.ndarray, r: np.ndarray, scale: str) -> tuple[np.ndarray, int]:
    n, p = J.shape
    dof = n - p
    # SVD pseudo-inverse: numerically safer than inverting JᵀJ, and exposes rank loss.
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    if s[-1] <= s[0] * 1e-12:
        raise NavinterpError("least-squares problem is rank deficient: the data do not determine all parameters")
    jtj_inv = (vt.T / s**2) @ vt
    if scale == "residual":
        s2 = float(r @ r) / dof if dof > 0 else np.nan
    elif scale == "at_least_one":  # absolute weights, inflated when the model misfits
        s2 = max(1.0, float(r @ r) / dof) if dof > 0 else 1.0
    else:  # "absolute": residuals are already in units of their standard deviation
        s2 = 1.0
    return jtj_inv * s2, dof


def linear(A: np.ndarray, y: np.ndarray, sigma: np.ndarray | None = None) -> Fit:
    """Linear least squares. With `sigma` (per row) the covariance is absolute (AᵀWA)⁻¹; without,
    it is scaled by the residual variance (NaN when the system is exactly determined)."""
    A = np.asarray(A, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if A.shape[0] < A.shape[1]:
        raise NavinterpError(f"{A.shape[0]} equations for {A.shape[1]} unknowns: too few data")
    w = np.asarray(1.0 if sigma is None else 1.0 / np.asarray(sigma, dtype=np.float64))
    Aw = A * (w[:, None] if np.ndim(w) else w)
    yw = y * w
    x, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    r = yw - Aw @ x
    cov, dof = _cov_from_jacobian(Aw, r, "absolute" if sigma is not None else "residual")
    return Fit(x, cov, y - A @ x, dof)


def nonlinear(
    fun: Callable[[np.ndarray], np.ndarray],
    jac: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    scale: str = "residual",
) -> Fit:
    """Nonlinear least squares (scipy, trust region, analytic Jacobian); cov from J at the solution.

    `scale`: "residual" (s² from the residuals), "absolute" (residuals pre-weighted by their σ) or
    "at_least_one" (pre-weighted, inflated by the reduced χ² when it exceeds 1)."""
    sol = least_squares(fun, np.asarray(x0, dtype=np.float64), jac=jac, method="trf", x_scale="jac",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=1000)
    if not sol.success:
        raise NavinterpError(f"least-squares fit did not converge: {sol.message}")
    cov, dof = _cov_from_jacobian(sol.jac, sol.fun, scale)
    return Fit(sol.x, cov, sol.fun, dof)


def propagate(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and covariance of f(x) by first-order propagation with a central-difference Jacobian."""
    x = np.asarray(x, dtype=np.float64)
    y0 = np.asarray(f(x), dtype=np.float64).ravel()
    J = np.empty((y0.size, x.size))
    for i in range(x.size):
        h = 1e-6 * max(abs(x[i]), np.sqrt(cov[i, i]), 1e-12)
        e = np.zeros_like(x)
        e[i] = h
        J[:, i] = (np.asarray(f(x + e)).ravel() - np.asarray(f(x - e)).ravel()) / (2 * h)
    return y0, J @ cov @ J.T
