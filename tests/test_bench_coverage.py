"""The coverage benchmark's noisy reference fixes (`benchmarks/bench_coverage.py`, issue 18): each
fix moved by its declared σ, seeded, GNSS fixes left as the simulator made them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from navinterp.model import Fixes

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_coverage import noisy_fixes, simulate


def _fixes(n: int = 4000) -> Fixes:
    rng = np.random.default_rng(7)
    t = np.arange(n, dtype=float)
    p = rng.uniform(-50.0, 50.0, (n, 3))
    p[::5, 2] = np.nan  # an axis not known at some fixes stays unknown
    sigma = np.column_stack([np.full(n, 0.05), rng.uniform(0.1, 2.0, n), np.full(n, 3.0)])
    return Fixes(t=t, position=p, sigma=sigma)


def test_noisy_fixes_move_by_their_declared_sigma():
    f = _fixes()
    noisy = noisy_fixes(f, np.random.default_rng(3))
    known = np.isfinite(f.position)
    assert np.array_equal(np.isfinite(noisy.position), known)
    assert np.array_equal(noisy.sigma, f.sigma) and np.array_equal(noisy.t, f.t)
    z = (noisy.position - f.position) / f.sigma  # N(0, 1) per known axis when the noise is σ's
    for a in range(3):
        za = z[known[:, a], a]
        # 3200–4000 draws: the sample std within ±5 % (≈ 4 standard errors), the mean within ±0.08
        assert abs(float(np.std(za)) - 1.0) < 0.05, (a, float(np.std(za)))
        assert abs(float(np.mean(za))) < 0.08
        assert 0.6 < float(np.mean(np.abs(za) < 1.0)) < 0.76  # 68 % within 1σ: Gaussian, not uniform
    # the metre-sized σ of z moves z by metres; the 5 cm of x by centimetres
    assert 2.5 < float(np.nanstd(noisy.position[:, 2] - f.position[:, 2])) < 3.5
    assert float(np.std(noisy.position[:, 0] - f.position[:, 0])) < 0.06


def test_noisy_fixes_are_seeded():
    f = _fixes(50)
    a = noisy_fixes(f, np.random.default_rng(11)).position
    b = noisy_fixes(f, np.random.default_rng(11)).position
    c = noisy_fixes(f, np.random.default_rng(12)).position
    assert np.array_equal(a, b, equal_nan=True)
    assert not np.allclose(a, c, equal_nan=True)


def test_noisy_fixes_refuse_an_axis_without_sigma():
    f = Fixes(t=[0.0, 1.0], position=[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="no declared σ"):
        noisy_fixes(f, np.random.default_rng(0))


def test_simulated_reference_fixes_carry_their_noise_and_are_reproducible():
    """thesis-walk's three reference fixes (σ 5 cm): moved from the truth by up to a few σ, the
    same for the same seed whether nominal or randomised, different for another seed."""
    res, _, exact = simulate("thesis-walk", 4, False, exact_fixes=True)
    _, _, noisy = simulate("thesis-walk", 4, False)
    _, _, again = simulate("thesis-walk", 4, True)
    _, _, other = simulate("thesis-walk", 5, False)
    truth = dict((name, p) for name, _, p in res.fixes)["fixes"]
    assert np.allclose(exact.position, truth, atol=1e-9)  # the simulator's fixes: the truth
    d = noisy.position - exact.position
    assert np.allclose(noisy.sigma, 0.05)
    assert 0.0 < float(np.max(np.abs(d))) < 5 * 0.05 and float(np.min(np.abs(d))) > 0.0
    assert np.array_equal(noisy.position, again.position)
    assert not np.allclose(other.position - truth, d)
