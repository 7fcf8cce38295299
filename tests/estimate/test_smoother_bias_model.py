"""The smoother's bias process (`bias_model`): on a simulated car whose accelerometer bias truly is a
first-order Gauss–Markov process, the gauss-markov option follows the true bias series more closely
than the random walk of the grade."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from simulated import read_back

from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets
from navinterp.sim.imu import TriadModel, mems_gyroscope

G = 9.80665
TAU = 30.0  # s
SIGMA = 0.05  # m/s², the industrial grade's accelerometer bias σ


def _car(seed: int):
    """The car preset (1 Hz GNSS σ 2.5 m, a 30 s outage) with an accelerometer whose only error
    besides its white noise is a Gauss–Markov bias of σ SIGMA and correlation time TAU (the
    simulator's own model), and a MEMS gyro without its constant errors; read back from its files."""
    acc = TriadModel(noise_density=70e-6 * G, bias_instability=SIGMA, bias_correlation_time=TAU)
    gyr = replace(mems_gyroscope(), bias_tc=(0.0,) * 3, scale_error=(0.0,) * 3, misalignment=(0.0,) * 6)
    sc = replace(presets.scenario("car", board="mems"), accelerometer=acc, gyroscope=gyr)
    return read_back(sc, seed, "gnss.csv")


def _bias_error(sol, res) -> np.ndarray:
    """|estimated − true| accelerometer bias (m/s², body axes) at the smoother's epochs."""
    m = sol.metadata
    true = res.bias_parts["accelerometer"]["gauss_markov_bias"]
    tb = np.stack([np.interp(m["epoch_t"], res.t, true[:, i]) for i in range(3)], axis=1)
    return np.abs(m["accel_bias"] - tb)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gauss_markov_biases_follow_a_gauss_markov_bias(seed):
    """Seeds 0, 1, 2 (RMS over the epochs and axes, m/s²): random walk 0.149, 0.067, 0.159;
    gauss-markov (τ = 30 s, the truth's) 0.061, 0.029, 0.041. The grade's walk (1e-4 m/s²/√s) cannot
    follow a bias that wanders by σ·√(2/τ) = 0.013 m/s²/√s; the horizontal path error at the samples
    falls with it (worst 22, 8.2, 18 m → 8.3, 2.2, 2.5 m)."""
    res, rec, fixes = _car(seed)
    common = dict(imu_grade="industrial", scale_factors=False, temperature_coefficients=False, misalignment=False)
    rw = interpolate(rec, fixes, "smoother", **common)
    gm = interpolate(rec, fixes, "smoother", bias_model="gauss-markov", accel_bias_time_s=TAU, **common)
    e_rw, e_gm = _bias_error(rw, res), _bias_error(gm, res)
    rms_rw, rms_gm = float(np.sqrt((e_rw**2).mean())), float(np.sqrt((e_gm**2).mean()))
    worst = [float(np.linalg.norm((s.position - res.truth.p)[:, :2], axis=1).max()) for s in (rw, gm)]
    print(f"seed {seed}: bias RMS {rms_rw:.4f} -> {rms_gm:.4f} m/s²; worst path {worst[0]:.2f} -> {worst[1]:.2f} m")
    assert rms_gm < 0.6 * rms_rw, (rms_gm, rms_rw)
    # the vertical bias, seen best by the GNSS heights, is followed to a fraction of its σ
    assert float(np.sqrt((e_gm[:, 2] ** 2).mean())) < 0.4 * SIGMA
    assert worst[1] < worst[0]


def test_bias_model_is_checked():
    _, rec, fixes = _car(0)
    with pytest.raises(NavinterpError, match="bias_model"):
        interpolate(rec, fixes, "smoother", bias_model="markov")
    with pytest.raises(NavinterpError, match="accel_bias_time_s"):
        interpolate(rec, fixes, "smoother", bias_model="gauss-markov", accel_bias_time_s=0.0)
