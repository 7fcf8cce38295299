"""Gyroscope: the thesis's three-orientation offsets, static offset and Allan-deviation noise
parameters recovered from simulated noise within the reported errors."""

from __future__ import annotations

import numpy as np
import pytest

from navinterp.calibration import gyroscope as gy
from navinterp.errors import NavinterpError

from .truth import coverage_2sigma

TABLE_4_5 = np.array([[2039.0647, 2177.8654, 2047.8297],   # x, y, z per recording (counts)
                      [2039.2433, 2179.1757, 2048.0541],
                      [2038.8643, 2178.3225, 2048.9727]])


def test_three_orientation_offsets_reproduce_table_4_6():
    o = gy.offset_from_orientations(TABLE_4_5, ["lying", "on edge", "on end"])
    np.testing.assert_allclose(o.offset, [2039.0574, 2178.4546, 2048.2855], atol=1e-4)
    np.testing.assert_allclose(o.stderr, TABLE_4_5.std(axis=0, ddof=1) / np.sqrt(3))
    # Table 4.7's one-hour offsets lie many standard errors away: the offset is not stable
    one_hour = np.array([2035.3417, 2187.9500, 2046.5979])
    assert np.all(np.abs(one_hour - o.offset) / o.stderr > 4)


def test_static_offset_within_reported_error_over_50_seeds():
    errs, ses = [], []
    for seed in range(50):
        rng = np.random.default_rng(seed)
        x = np.array([0.03, -0.05, 0.02]) + 0.01 * rng.standard_normal((5000, 3))
        o = gy.static_offset(x)
        errs.append(o.offset - [0.03, -0.05, 0.02])
        ses.append(o.stderr)
    assert coverage_2sigma(np.array(errs), np.array(ses)) >= 0.85
    assert np.mean(ses) == pytest.approx(0.01 / np.sqrt(5000), rel=0.1)


def test_allan_white_noise_density_and_bias_instability():
    rate, n = 100.0, 200_000
    N, K = 0.002, 1e-4  # rad/s/√Hz (ARW) and rad/s/√s (rate random walk)
    rng = np.random.default_rng(0)
    white = N * np.sqrt(rate) * rng.standard_normal((n, 2))
    x = white + np.cumsum(K / np.sqrt(rate) * rng.standard_normal((n, 2)), axis=0)
    av = gy.allan_deviation(x, rate)
    p = gy.noise_parameters(av)
    assert np.all(np.abs(p.white_noise_density - N) < 3 * p.white_noise_density_stderr)
    assert np.all(np.abs(p.white_noise_density - N) < 0.03 * N)
    # white + random walk: σ² = N²/τ + K²τ/3, minimum at τ* = √3 N/K with σ² = 2NK/√3
    t_star, s_min = np.sqrt(3) * N / K, np.sqrt(2 * N * K / np.sqrt(3))
    floor_err = np.abs(p.bias_instability * gy.BIAS_INSTABILITY_FACTOR - s_min)
    assert np.all(floor_err < 0.2 * s_min)
    assert np.all(floor_err < 3 * p.bias_instability_stderr * gy.BIAS_INSTABILITY_FACTOR)
    assert np.all((p.tau_min > t_star / 2.5) & (p.tau_min < t_star * 2.5))
    # the Allan deviation of pure white noise at τ = 1 s equals N
    i = np.argmin(np.abs(av.tau - 1.0))
    assert np.allclose(av.adev[i] * np.sqrt(av.tau[i]), N, rtol=0.05)


def test_allan_white_noise_coverage_over_seeds():
    errs, ses = [], []
    for seed in range(50):
        x = 0.01 * np.sqrt(50.0) * np.random.default_rng(seed).standard_normal(20_000)
        p = gy.noise_parameters(gy.allan_deviation(x, 50.0))
        errs.append(p.white_noise_density - 0.01)
        ses.append(p.white_noise_density_stderr)
    assert coverage_2sigma(np.array(errs), np.array(ses)) >= 0.85


def test_short_recordings_are_refused():
    with pytest.raises(NavinterpError, match="Allan deviation needs a long static recording"):
        gy.allan_deviation(np.zeros(50), 10.0)
    with pytest.raises(NavinterpError, match=r"need \(n >= 2"):
        gy.offset_from_orientations(TABLE_4_5[:1])
