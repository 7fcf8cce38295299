"""Accelerometer and gyro error models (SI units, body frame), and the two boards' defaults.

One triad's measurement, in this order:
  y = (I + diag(scale_error + scale_tc·ΔT))·M·x + bias + bias_tc·ΔT + b_GM(t) + b_RW(t) + n(t),
then saturation at ±range and quantization to `resolution` (MEMS; the thesis board is quantized to
ADC counts by `board_log_writer`). ΔT = T − T_cal (°C). M = I + off-diagonal misalignment
(non-orthogonal sensitive axes). n is white with std noise_density·√rate (density in unit/√Hz,
the Allan-variance convention: σ = N/√Δt); b_GM is a first-order Gauss–Markov bias ("bias
instability") of std `bias_instability` and correlation time `bias_correlation_time`; b_RW is a
random walk growing as random_walk·√t.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.signal import lfilter

from .temperature import T_CAL_C

G = 9.80665
DEG = np.pi / 180.0


@dataclass(frozen=True)
class TriadModel:
    """Error parameters of a three-axis sensor, in its SI unit (m/s² or rad/s). Defaults are
    error-free; see `thesis_accelerometer()` etc. for justified values."""

    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)  # unit, constant turn-on bias
    scale_error: tuple[float, float, float] = (0.0, 0.0, 0.0)  # fraction
    misalignment: tuple[float, float, float, float, float, float] = (0.0,) * 6  # rad: xy xz yx yz zx zy
    noise_density: float = 0.0  # unit/√Hz
    bias_instability: float = 0.0  # unit, std of the Gauss–Markov bias
    bias_correlation_time: float = 100.0  # s
    random_walk: float = 0.0  # unit/√s
    bias_tc: tuple[float, float, float] = (0.0, 0.0, 0.0)  # unit per °C
    scale_tc: float = 0.0  # fraction per °C
    t_cal_c: float = T_CAL_C  # °C
    range: float = np.inf  # unit, ± full scale
    resolution: float = 0.0  # unit per LSB; 0 = not quantized here

    def matrix(self) -> np.ndarray:
        xy, xz, yx, yz, zx, zy = self.misalignment
        return np.array([[1.0, xy, xz], [yx, 1.0, yz], [zx, zy, 1.0]])

    def describe(self) -> dict:
        d = asdict(self)
        d["range"] = None if not np.isfinite(self.range) else self.range
        return d

    def measure(self, x: np.ndarray, t: np.ndarray, temperature_c: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, dict]:
        """The measured (N, 3) triad for the true body-frame values `x` (N, 3) at times `t` (s,
        uniformly sampled), and the stochastic bias parts drawn (for the truth record)."""
        n = len(t)
        dt = float(np.median(np.diff(t))) if n > 1 else 1.0
        dT = (np.asarray(temperature_c) - self.t_cal_c)[:, None]
        y = (x @ self.matrix().T) * (1.0 + np.asarray(self.scale_error) + self.scale_tc * dT)
        y = y + np.asarray(self.bias) + np.asarray(self.bias_tc) * dT
        # draw every stream even when its parameter is zero: a changed parameter never reshuffles others
        w_gm, w_rw, w_n = rng.standard_normal((3, n, 3))
        phi = np.exp(-dt / self.bias_correlation_time)
        gm = np.zeros((n, 3))
        if self.bias_instability:
            drive = self.bias_instability * np.sqrt(1 - phi**2) * w_gm
            drive[0] = self.bias_instability * w_gm[0]  # stationary start
            gm = lfilter([1.0], [1.0, -phi], drive, axis=0)
        rw = np.cumsum(self.random_walk * np.sqrt(dt) * w_rw, axis=0)
        rw -= rw[0]
        y = y + gm + rw + self.noise_density / np.sqrt(dt) * w_n
        y = np.clip(y, -self.range, self.range)
        if self.resolution:
            y = np.round(y / self.resolution) * self.resolution
        return y, {"gauss_markov_bias": gm, "random_walk_bias": rw}


def thesis_accelerometer() -> TriadModel:
    """ADXL320 (±5 g) on the thesis board. Noise 250 µg/√Hz (ADXL320 datasheet); bias a few ADC
    counts (0.07 m/s² each) and scale errors ~1 % — assumed, of the size the thesis's online
    calibration must find; misalignment 0.2° (assumed hand assembly); bias instability 1 mg with
    100 s correlation (assumed, consumer MEMS of 2006). The temperature drift is the thesis's count
    model (thesis.toml), applied by the board-log writer, so bias_tc/scale_tc are zero here."""
    m = 0.2 * DEG
    return TriadModel(bias=(0.25, -0.15, 0.35), scale_error=(0.01, -0.008, 0.005),
                      misalignment=(m, -m, 0.5 * m, m, -0.5 * m, 0.7 * m),
                      noise_density=250e-6 * G, bias_instability=1e-3 * G, bias_correlation_time=100.0,
                      random_walk=0.0, range=5 * G)


def thesis_gyroscope() -> TriadModel:
    """CG-L53/CG-L43 rate gyros (0.66 mV per °/s). Bias: a few counts (0.0161 rad/s each) away from
    the Table 4.6 offsets, as the thesis's 1-hour recording found (Table 4.7); noise 0.05 °/s/√Hz
    and a 0.01 °/s/√s rate random walk (assumed: ceramic vibrating gyros of that era); scale errors
    ~2 % and 0.5° misalignment (assumed; hand-mounted single-axis gyros)."""
    m = 0.5 * DEG
    return TriadModel(bias=(0.03, -0.05, 0.02), scale_error=(0.02, -0.015, 0.01),
                      misalignment=(m, -m, 0.5 * m, m, -0.5 * m, 0.7 * m),
                      noise_density=0.05 * DEG, bias_instability=0.0, random_walk=0.01 * DEG)


def mems_accelerometer() -> TriadModel:
    """A typical modern MEMS IMU accelerometer (ICM-42688-P class, datasheet values): ±16 g,
    16-bit (0.488 mg/LSB), noise 70 µg/√Hz, bias 20 mg and 0.5 % scale (turn-on tolerances, one
    draw fixed here), offset tempco 0.15 mg/°C, sensitivity tempco 0.005 %/°C; bias instability
    40 µg (typical Allan minimum, 100 s correlation); misalignment 0.1° (assumed, after factory trim)."""
    m = 0.1 * DEG
    return TriadModel(bias=(0.02 * G, -0.015 * G, 0.01 * G), scale_error=(0.005, -0.004, 0.003),
                      misalignment=(m, -m, 0.5 * m, m, -0.5 * m, 0.7 * m),
                      noise_density=70e-6 * G, bias_instability=40e-6 * G, bias_correlation_time=100.0,
                      bias_tc=(0.15e-3 * G, -0.1e-3 * G, 0.12e-3 * G), scale_tc=5e-5,
                      range=16 * G, resolution=32 * G / 65536)


def mems_gyroscope() -> TriadModel:
    """A typical modern MEMS gyro (ICM-42688-P class): ±2000 °/s, 16-bit (0.061 °/s/LSB), noise
    0.0028 °/s/√Hz, bias 0.5 °/s (turn-on), tempco 0.005 °/s/°C, bias instability 5 °/h (Allan
    minimum, assumed 100 s), rate random walk 0.001 °/s/√s (assumed); 0.1° misalignment."""
    m = 0.1 * DEG
    return TriadModel(bias=(0.5 * DEG, -0.3 * DEG, 0.4 * DEG), scale_error=(0.003, -0.002, 0.002),
                      misalignment=(m, -m, 0.5 * m, m, -0.5 * m, 0.7 * m),
                      noise_density=0.0028 * DEG, bias_instability=5 / 3600 * DEG, bias_correlation_time=100.0,
                      random_walk=0.001 * DEG, bias_tc=(0.005 * DEG, -0.004 * DEG, 0.003 * DEG),
                      range=2000 * DEG, resolution=4000 * DEG / 65536)
