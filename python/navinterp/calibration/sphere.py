"""Fitting readings of a vector of constant norm (gravity at rest, the local magnetic field):
find b and K such that |K (m - b)| = target for every reading m.

K is parametrised by six numbers: lower triangular (accelerometer scale + misalignment; an upper
rotation cannot be seen from norms, so the triangular form is the identifiable one) or symmetric
(magnetometer soft iron). The Jacobian is analytic.
"""

from __future__ import annotations

import numpy as np

from . import _lsq

# (row, col) of the six parameters after the three offsets: diagonal first, then off-diagonal.
_DIAG = ((0, 0), (1, 1), (2, 2))
_LOWER = ((1, 0), (2, 0), (2, 1))


def matrix(k: np.ndarray, form: str) -> np.ndarray:
    """The 3×3 matrix from its six parameters (form "lower" or "symmetric")."""
    K = np.zeros((3, 3))
    for v, (i, j) in zip(k[:3], _DIAG, strict=True):
        K[i, j] = v
    for v, (i, j) in zip(k[3:6], _LOWER, strict=True):
        K[i, j] = v
        if form == "symmetric":
            K[j, i] = v
    return K


def parameters(K: np.ndarray, form: str) -> np.ndarray:
    if form == "symmetric":
        K = 0.5 * (K + K.T)
    return np.array([K[i, j] for i, j in _DIAG + _LOWER])


def fit(m: np.ndarray, b0: np.ndarray, K0: np.ndarray, form: str, target: float = 1.0,
        sigma: np.ndarray | None = None, scale: str = "residual") -> _lsq.Fit:
    """Least squares for x = (b, k): residuals (|K(m - b)| - target) / sigma. The data are centred
    on their mean first (offsets of ~2000 counts would otherwise dominate the conditioning)."""
    m = np.asarray(m, dtype=np.float64)
    mean = m.mean(axis=0)
    mc = m - mean
    w = np.ones(len(m)) if sigma is None else 1.0 / np.asarray(sigma, dtype=np.float64)

    def fun(x):
        d = mc - x[:3]
        return (np.linalg.norm(d @ matrix(x[3:], form).T, axis=1) - target) * w

    def jac(x):
        K = matrix(x[3:], form)
        d = mc - x[:3]
        u = d @ K.T
        g = u / np.linalg.norm(u, axis=1)[:, None]  # d|u|/du
        J = np.empty((len(m), 9))
        J[:, :3] = -g @ K
        for c, (i, j) in enumerate(_DIAG):
            J[:, 3 + c] = g[:, i] * d[:, j]
        for c, (i, j) in enumerate(_LOWER):
            J[:, 6 + c] = g[:, i] * d[:, j] + (g[:, j] * d[:, i] if form == "symmetric" else 0.0)
        return J * w[:, None]

    x0 = np.concatenate([np.asarray(b0, dtype=np.float64) - mean, parameters(np.asarray(K0), form)])
    f = _lsq.nonlinear(fun, jac, x0, scale=scale)
    f.x[:3] += mean
    f.residuals = f.residuals / w  # back to the units of `target`
    return f
