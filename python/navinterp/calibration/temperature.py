"""Temperature coefficients of the thesis's linear drift model (eq. 4.7/4.18):

    a_corr = c·(T - T_cal)·a + a,   with a_corr constant for a static sensor,

so a = a_ref - c·(T - T_cal)·a is linear in (a_ref, c): least squares over every sample of two or
more static recordings at different temperatures, or of one recording with a temperature ramp.
T and T_cal in the unit the board uses (the thesis: raw counts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import NavinterpError
from . import _lsq


@dataclass
class TemperatureCoefficient:
    coefficient: np.ndarray  # c per axis (K,), or (1,) when fitted common to all axes; 1 / temperature unit
    coefficient_stderr: np.ndarray  # NaN when the data determine the fit exactly (e.g. two table means)
    reference: np.ndarray  # a_ref per axis: the value the model maps every sample to (unit of a)
    reference_stderr: np.ndarray
    t_cal: float
    temperature_range: tuple[float, float]
    n_samples: int
    residual_rms: float
    dof: int
    sources: list[str] = field(default_factory=list)

    def apply(self, values: np.ndarray, temperature: np.ndarray) -> np.ndarray:
        v = np.asarray(values, dtype=np.float64)
        c = self.coefficient if v.ndim == 2 else self.coefficient[0]
        dt = np.asarray(temperature, dtype=np.float64) - self.t_cal
        return v + (dt[:, None] if v.ndim == 2 else dt) * c * v


def fit_temperature_coefficient(
    temperature: np.ndarray,
    values: np.ndarray,
    t_cal: float | None = None,
    common: bool = False,
    sigma: np.ndarray | None = None,
    source: str = "data",
) -> TemperatureCoefficient:
    """Least-squares temperature coefficients with standard errors.

    `temperature` (N,), `values` (N,) or (N, K) from static recordings (all samples, concatenated).
    `t_cal` defaults to the mean temperature. `common=True` fits one coefficient for all K axes
    (the thesis used the z axis alone). `sigma` (N,) makes the covariance absolute (e.g. the
    standard errors of recording means); otherwise it comes from the residual variance, which
    assumes uncorrelated noise between samples."""
    T = np.asarray(temperature, dtype=np.float64).ravel()
    a = np.asarray(values, dtype=np.float64)
    a2 = a.reshape(len(a), -1)
    if len(a2) != len(T):
        raise NavinterpError(f"{source}: {len(T)} temperature samples but {len(a2)} sensor samples")
    bad = ~(np.isfinite(T) & np.all(np.isfinite(a2), axis=1))
    if bad.any():
        raise NavinterpError(f"{source}: {bad.sum()} samples have non-finite temperature or values "
                             f"(first at {np.argmax(bad)})")
    spread = float(np.std(T)) if len(T) else 0.0
    noise = float(np.std(np.diff(T)) / np.sqrt(2)) if len(T) > 10 else 0.0
    if spread == 0 or spread < 3 * noise:
        raise NavinterpError(
            f"{source}: the temperature varies by only {spread:.4g} (standard deviation; range "
            f"{np.ptp(T) if len(T) else 0:.4g}, sample noise {noise:.3g}); a temperature coefficient needs "
            f"static recordings at clearly different temperatures (a spread of at least {3 * noise:.3g}), "
            "e.g. one indoors and one outdoors, or a temperature ramp")
    t_cal = float(np.mean(T)) if t_cal is None else float(t_cal)
    n, k = a2.shape
    dT = T - t_cal
    mean = a2.mean(axis=0)
    # One row per (sample, axis): unknowns (a_ref_1..a_ref_K [centred on the mean], c or c_1..c_K).
    n_c = 1 if common else k
    A = np.zeros((n * k, k + n_c))
    for j in range(k):
        rows = slice(j * n, (j + 1) * n)
        A[rows, j] = 1.0
        A[rows, k + (0 if common else j)] = -dT * a2[:, j]
    y = (a2 - mean).T.ravel()
    s = None if sigma is None else np.tile(np.asarray(sigma, dtype=np.float64).ravel(), k)
    f = _lsq.linear(A, y, s)
    se = f.stderr
    return TemperatureCoefficient(
        coefficient=f.x[k:], coefficient_stderr=se[k:],
        reference=f.x[:k] + mean, reference_stderr=se[:k],
        t_cal=t_cal, temperature_range=(float(T.min()), float(T.max())), n_samples=n,
        residual_rms=f.rms, dof=f.dof, sources=[source],
    )
