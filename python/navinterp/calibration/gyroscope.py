"""Gyroscope: static offsets, the thesis's three-orientation offsets, and the Allan deviation with
the white-noise density (angle random walk) and bias instability read off it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import NavinterpError

BIAS_INSTABILITY_FACTOR = np.sqrt(2 * np.log(2) / np.pi)  # 0.664: flat Allan floor = 0.664 · B


@dataclass
class Offset:
    """Per-axis mean of a static recording with its standard error (batch means, so that slow
    correlated noise widens it instead of being ignored)."""

    offset: np.ndarray
    stderr: np.ndarray
    n_samples: int
    sources: list[str] = field(default_factory=list)


def static_offset(rate: np.ndarray, source: str = "data", n_batches: int = 20) -> Offset:
    g = np.asarray(rate, dtype=np.float64)
    g2 = g.reshape(len(g), -1)
    if len(g2) < 2:
        raise NavinterpError(f"{source}: {len(g2)} samples, a static offset needs at least 2")
    if not np.all(np.isfinite(g2)):
        raise NavinterpError(f"{source}: non-finite gyro samples (first at {np.argmax(~np.all(np.isfinite(g2), 1))})")
    mean = g2.mean(axis=0)
    if len(g2) >= 10 * n_batches:
        m = len(g2) // n_batches
        # Centre before summing, then the scatter of batch means gives the standard error.
        batches = (g2[: m * n_batches] - mean).reshape(n_batches, m, -1).mean(axis=1)
        se = batches.std(axis=0, ddof=1) / np.sqrt(n_batches)
    else:
        se = g2.std(axis=0, ddof=1) / np.sqrt(len(g2))
    return Offset(mean.reshape(g.shape[1:]), se.reshape(g.shape[1:]), len(g2), [source])


def offset_from_orientations(means: np.ndarray, sources: list[str] | None = None) -> Offset:
    """The thesis's procedure (Table 4.5 -> 4.6): the offset is the mean over static recordings in
    different orientations; its standard error is the scatter between them / sqrt(n). (Earth rate,
    15°/h, is far below this board's resolution, so orientation does not change the true offset.)"""
    m = np.asarray(means, dtype=np.float64)
    if m.ndim != 2 or len(m) < 2:
        raise NavinterpError(f"offsets from orientations need (n >= 2, axes) recording means, got shape {m.shape}")
    return Offset(m.mean(axis=0), m.std(axis=0, ddof=1) / np.sqrt(len(m)), len(m), list(sources or []))


@dataclass
class AllanDeviation:
    tau: np.ndarray  # s
    adev: np.ndarray  # (n_tau,) or (n_tau, K), unit of the rate
    rel_error: np.ndarray  # approximate 1-σ relative error of each adev (number of clusters)


def allan_deviation(rate: np.ndarray, sample_rate: float, taus: np.ndarray | None = None) -> AllanDeviation:
    """Overlapping Allan deviation of a rate series (IEEE Std 952) from the cumulative angle.

    The series is centred before summing, so long recordings keep their precision."""
    x = np.asarray(rate, dtype=np.float64)
    x2 = x.reshape(len(x), -1)
    n = len(x2)
    if n < 100:
        raise NavinterpError(f"{n} samples: an Allan deviation needs a long static recording (>= 100 samples)")
    dt = 1.0 / sample_rate
    theta = np.vstack([np.zeros((1, x2.shape[1])), np.cumsum(x2 - x2.mean(axis=0), axis=0) * dt])
    if taus is None:
        m = np.unique(np.logspace(0, np.log10((n - 1) // 3), 60).astype(int))
    else:
        m = np.unique(np.round(np.asarray(taus) / dt).astype(int))
        m = m[(m >= 1) & (m <= (n - 1) // 2)]
    out = np.empty((len(m), x2.shape[1]))
    for i, mi in enumerate(m):
        d = theta[2 * mi:] - 2 * theta[mi:-mi] + theta[: -2 * mi]
        out[i] = np.sqrt(np.mean(d**2, axis=0) / (2 * (mi * dt) ** 2))
    rel = 1.0 / np.sqrt(2 * (n / m - 1))
    return AllanDeviation(m * dt, out.reshape((len(m), *x.shape[1:])), rel)


@dataclass
class NoiseParameters:
    """Read off an Allan deviation: white-noise density N (rate unit · √s, i.e. rate/√Hz: the
    -1/2 slope at τ = 1 s) and the flat minimum (bias instability B = minimum / 0.664)."""

    white_noise_density: np.ndarray
    white_noise_density_stderr: np.ndarray
    bias_instability: np.ndarray
    bias_instability_stderr: np.ndarray
    tau_min: np.ndarray  # s, where the minimum is


def noise_parameters(av: AllanDeviation, slope_tolerance: float = 0.1) -> NoiseParameters:
    adev = av.adev.reshape(len(av.tau), -1)
    lt = np.log(av.tau)
    N, Nse, B, Bse, tmin = [], [], [], [], []
    for j in range(adev.shape[1]):
        la = np.log(adev[:, j])
        slope = np.gradient(la, lt)
        white = np.abs(slope + 0.5) < slope_tolerance
        # Only the leading run of -1/2 slope: later crossings (e.g. near a minimum) are not white noise.
        first_bad = np.argmax(~white) if not white.all() else len(white)
        sel = np.arange(first_bad)
        if sel.size < 2:
            raise NavinterpError(
                f"axis {j}: the Allan deviation shows no -1/2 slope at short τ "
                f"(slope {slope[0]:.2f} at τ = {av.tau[0]:.3g} s); white noise cannot be read off")
        est = adev[sel, j] * np.sqrt(av.tau[sel])  # the -1/2 line evaluated at τ = 1 s
        k = sel[len(sel) // 2]  # neighbouring τ are correlated: take the error of a middle one
        N.append(np.median(est))
        Nse.append(np.median(est) * av.rel_error[k])
        i = int(np.argmin(adev[:, j]))
        B.append(adev[i, j] / BIAS_INSTABILITY_FACTOR)
        Bse.append(B[-1] * av.rel_error[i])
        tmin.append(av.tau[i])
    shape = av.adev.shape[1:]
    return NoiseParameters(*(np.array(v).reshape(shape) for v in (N, Nse, B, Bse, tmin)))
