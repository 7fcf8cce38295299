"""Zero-velocity detection for the navigation filter: the stances of a foot-mounted IMU (SHOE,
the stance hypothesis optimal detector of Skog et al., IEEE TBME 57(11), 2010) and whether a
recording is foot-mounted at all."""

from __future__ import annotations

import numpy as np

from ..model import Recording
from ..units import STANDARD_GRAVITY


def _window_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Mean over a centred window of n samples (x centred first: no cancellation in the sums)."""
    x = np.asarray(x, dtype=np.float64)
    m = len(x)
    c = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
    half = n // 2
    lo = np.clip(np.arange(m) - half, 0, m)
    hi = np.clip(np.arange(m) + half + 1, 0, m)
    k = (hi - lo).reshape((-1, *(1,) * (x.ndim - 1)))
    return (c[hi] - c[lo]) / k


def shoe_statistic(recording: Recording, window_s: float = 0.05, accel_sigma_m_s2: float = 0.3,
                   gyro_sigma_rad_s: float = 0.1) -> np.ndarray:
    """The SHOE test statistic per sample: over a centred window, the mean of
    |f − g·f̄/|f̄||²/σ_a² + |ω|²/σ_g², dimensionless (small at rest). The σ are the detector's
    weights (m/s², rad/s), set above the sensor noise of a foot-worn MEMS at heel contact."""
    t = recording.t
    dt = float(np.median(np.diff(t)))
    n = max(3, round(window_s / dt) | 1)
    f = recording["accelerometer"].data
    w = recording["gyroscope"].data
    fbar = _window_mean(f, n)
    u = fbar / np.maximum(np.linalg.norm(fbar, axis=1, keepdims=True), 1e-9)
    # |f − g·u|² averaged over the window = mean|f|² − 2 g u·mean(f) + g²; computed directly
    # per sample against its own window's direction (the window is short)
    d2 = np.sum((f - STANDARD_GRAVITY * u) ** 2, axis=1)
    stat = _window_mean(d2, n) / accel_sigma_m_s2**2 + _window_mean(np.sum(w * w, axis=1), n) / gyro_sigma_rad_s**2
    return stat


def otsu_threshold(values: np.ndarray, bins: int = 128) -> float:
    """The threshold that best splits `values` into two classes (Otsu, 1979: the largest
    between-class variance), over a histogram of `bins`."""
    hist, edges = np.histogram(values, bins=bins)
    centres = 0.5 * (edges[1:] + edges[:-1])
    w0 = np.cumsum(hist)
    w1 = w0[-1] - w0
    m0 = np.cumsum(hist * centres)
    mu0 = m0 / np.maximum(w0, 1)
    mu1 = (m0[-1] - m0) / np.maximum(w1, 1)
    between = w0 * w1 * (mu0 - mu1) ** 2
    return float(edges[1:][int(np.argmax(between[:-1]))])


def stance_threshold(statistic: np.ndarray) -> float:
    """The SHOE threshold for this recording: the valley between the stance and swing modes of the
    statistic's logarithm (Otsu), within 3 … 1000 — a fixed γ suits one sensor and one gait only
    (real feet rock on the ground: 10–100 where a simulated one reads 0.2)."""
    log = np.log10(np.maximum(statistic, 1e-12))
    return float(np.clip(10 ** otsu_threshold(log), 3.0, 1000.0))


def stance_mask(recording: Recording, threshold: float | None = None, **kwargs) -> np.ndarray:
    """True in the stances of a foot-mounted IMU: the SHOE statistic below `threshold` (None: from
    the recording, `stance_threshold`)."""
    stat = shoe_statistic(recording, **kwargs)
    return stat < (stance_threshold(stat) if threshold is None else threshold)


def foot_mounted(recording: Recording) -> bool:
    """A foot-mounted IMU: the foot swings fast (gyro norm above 3 rad/s in at least 5 % of the
    samples: hand-held and vehicle sensors stay below 2 rad/s) and rests between the swings
    (stances are 20–80 % of the samples, at least 6 of them)."""
    if "gyroscope" not in recording or "accelerometer" not in recording or len(recording) < 100:
        return False
    w = np.linalg.norm(recording["gyroscope"].data, axis=1)
    if np.mean(w > 3.0) < 0.05:
        return False
    m = stance_mask(recording)
    share = float(np.mean(m))
    starts = int(np.sum(np.diff(m.astype(np.int8)) == 1))
    return 0.2 <= share <= 0.8 and starts >= 6
