"""Still periods: where the board is at rest, its velocity is zero — a free pseudo-fix for every
double-integration method (zero-velocity updates). Found from the sensors alone: the
accelerometer norm and the gyro rate barely vary over a short window."""

from __future__ import annotations

import numpy as np

from ..model import Recording


def _moving_std(x: np.ndarray, n: int) -> np.ndarray:
    """Standard deviation over a centred window of n samples, per column (centred before the
    cumulative sums, so that an offset like gravity costs no precision)."""
    x = np.asarray(x, dtype=float)
    x = x - np.median(x, axis=0)
    c1 = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
    c2 = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x * x, axis=0)])
    m = len(x)
    half = n // 2
    lo = np.clip(np.arange(m) - half, 0, m)
    hi = np.clip(np.arange(m) + half + 1, 0, m)
    k = (hi - lo).reshape((-1, *(1,) * (x.ndim - 1)))
    mean = (c1[hi] - c1[lo]) / k
    return np.sqrt(np.maximum((c2[hi] - c2[lo]) / k - mean**2, 0.0))


def still_mask(recording: Recording, window_s: float = 0.5, accel_std_m_s2: float = 0.15,
               gyro_std_rad_s: float | None = 0.03) -> np.ndarray:
    """True where the board is at rest: over `window_s` the accelerometer norm varies by less than
    `accel_std_m_s2` (std) and each gyro axis by less than `gyro_std_rad_s` (the rates themselves
    may carry uncalibrated offsets). Defaults sit between a 12-bit board's noise and quantization
    (~0.03 m/s², ~0.005 rad/s) and hand-held walking (~1 m/s², ~0.3 rad/s). `gyro_std_rad_s=None`
    ignores the gyro: a walker turning round on the spot has no steps in the accelerometer and no
    velocity, though the board rotates."""
    t = recording.t
    n = max(3, round(window_s / float(np.median(np.diff(t)))))
    a = np.linalg.norm(recording["accelerometer"].data, axis=1)
    still = _moving_std(a, n) < accel_std_m_s2
    if "gyroscope" in recording and gyro_std_rad_s is not None:
        still &= np.all(_moving_std(recording["gyroscope"].data, n) < gyro_std_rad_s, axis=1)
    return still


def walking(recording: Recording, band_hz: tuple[float, float] = (1.3, 2.8), share: float = 0.25,
            step_rms_m_s2: float = 0.5) -> bool:
    """True when the accelerometer norm shows steps: at least `share` of its variance between
    0.3 and 10 Hz lies in the step band (default 1.3–2.8 Hz, walking to jogging cadence), and that
    band carries at least `step_rms_m_s2` RMS. Steps of a hand-held or body-worn sensor reach
    1–6 m/s² (simulated and real walks here); a car's suspension (0.3 m/s² in the 2025 drive), a
    trolley's smooth motion do not. This is what makes "steady accelerometer = standing" safe."""
    t = recording.t
    if len(t) < 64:
        return False
    rate = 1.0 / float(np.median(np.diff(t)))  # the median: a gap in the recording must not lower it
    acc = recording["accelerometer"].data
    # Welch-style: the mean spectrum of up to 64 windows of ~20 s spread over the recording, so
    # that a 37-hour log costs what a 20-minute one does
    m = int(min(len(acc), max(64, 2 ** np.ceil(np.log2(20.0 * rate)))))
    starts = np.unique(np.linspace(0, len(acc) - m, min(64, max(1, len(acc) // m))).astype(int))
    seg = np.stack([np.linalg.norm(acc[s0:s0 + m], axis=1) for s0 in starts])
    seg = seg - seg.mean(axis=1, keepdims=True)
    f = np.fft.rfftfreq(m, 1.0 / rate)
    band = (f >= band_hz[0]) & (f <= band_hz[1])
    spectra = np.fft.rfft(seg * np.hanning(m), axis=1)
    power = (np.abs(spectra) ** 2).mean(axis=0)
    total = power[(f >= 0.3) & (f <= 10.0)].sum()
    in_band = np.fft.irfft(np.where(band, np.fft.rfft(seg, axis=1), 0.0), m, axis=1)
    rms = float(np.sqrt((in_band**2).mean()))
    return bool(total > 0 and power[band].sum() >= share * total and rms >= step_rms_m_s2)


def still_intervals(recording: Recording, min_duration_s: float = 0.5, **kwargs) -> list[tuple[float, float]]:
    """The still periods (start, end) in s lasting at least `min_duration_s`."""
    m = still_mask(recording, **kwargs)
    t = recording.t
    edges = np.flatnonzero(np.diff(np.concatenate([[0], m.astype(np.int8), [0]])))
    out = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        if t[b - 1] - t[a] >= min_duration_s:
            out.append((float(t[a]), float(t[b - 1])))
    return out


def zero_velocity_times(intervals: list[tuple[float, float]], spacing_s: float = 0.5) -> np.ndarray:
    """Times inside still periods at which to state v = 0: every `spacing_s`, both ends included."""
    times = [np.linspace(a, b, max(2, int((b - a) / spacing_s) + 1)) for a, b in intervals]
    return np.unique(np.concatenate(times)) if times else np.zeros(0)


def turning(recording: Recording, rate_rad_s: float = 0.2) -> bool:
    """Whether the gyroscope shows the board turning: the 95th percentile of the rate about its
    median (the bias) above `rate_rad_s`. False without a gyroscope. `auto` takes the parallel
    board's model where it is False; the smoother holds the attitude (`constant_attitude`)."""
    if "gyroscope" not in recording:
        return False
    g = recording["gyroscope"].data
    return bool(np.percentile(np.linalg.norm(g - np.median(g, axis=0), axis=1), 95) > rate_rad_s)
