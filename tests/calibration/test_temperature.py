"""Temperature coefficients: the thesis's Table 4.2/4.4 values, and simulated drift recovered within
the reported standard errors."""

from __future__ import annotations

import numpy as np
import pytest

from navinterp.calibration.temperature import fit_temperature_coefficient
from navinterp.errors import NavinterpError

from .truth import coverage_2sigma

T_CAL = 2261.0136


def test_thesis_table_averages_give_its_coefficients():
    T = np.array([2261.0136, 1463.0238])
    acc = fit_temperature_coefficient(T, np.array([2120.0754, 2147.5679]), t_cal=T_CAL, source="Table 4.2")
    gyr = fit_temperature_coefficient(T, np.array([2169.1776, 2216.3144]), t_cal=T_CAL, source="Table 4.4")
    # to the precision of the tables' 4-decimal means (±5e-5 counts in 27.5: 2e-6 relative)
    assert acc.coefficient[0] == pytest.approx(1.6042417e-5, rel=2e-6)
    assert gyr.coefficient[0] == pytest.approx(2.6652104e-5, rel=2e-6)
    assert acc.reference[0] == pytest.approx(2120.0754, abs=1e-9)  # the indoor value, at T_cal
    assert acc.dof == 0 and np.isnan(acc.coefficient_stderr[0])  # two means: exactly determined
    # with the standard errors of the means the covariance is absolute
    w = fit_temperature_coefficient(T, np.array([2120.0754, 2147.5679]), t_cal=T_CAL, sigma=np.array([0.05, 0.05]))
    expected = 0.05 * np.hypot(1, 2120.0754 / 2147.5679) / (797.9898 * 2147.5679)
    # (the linear form treats a in the regressor as exact: its √2 instead of √(1 + (a1/a2)²), 0.6 % more)
    assert w.coefficient_stderr[0] == pytest.approx(expected, rel=0.01)
    assert w.coefficient_stderr[0] == pytest.approx(0.05 * np.sqrt(2) / (797.9898 * 2147.5679), rel=1e-6)


def simulate(seed, ramp=False, n=2000, coef=(1.6e-5, -0.8e-5, 2.4e-5), ref=(2048.0, 2030.0, 2120.0)):
    """Static counts whose drift-corrected value is constant: a = ref / (1 + c (T - T_cal)) + noise."""
    rng = np.random.default_rng(seed)
    if ramp:
        T = np.linspace(1500, 2300, n)
    else:
        T = np.concatenate([np.full(n // 2, 2261.0), np.full(n // 2, 1463.0)])
    T_meas = T + rng.normal(0, 0.5, n)
    a = np.asarray(ref) / (1 + np.outer(T - T_CAL, coef)) + rng.normal(0, 1.0, (n, 3))
    return T_meas, a, np.asarray(coef), np.asarray(ref)


@pytest.mark.parametrize("ramp", [False, True])
def test_recovers_per_axis_coefficients_within_reported_errors(ramp):
    errs, ses = [], []
    for seed in range(50):
        T, a, coef, ref = simulate(seed, ramp)
        f = fit_temperature_coefficient(T, a, t_cal=T_CAL)
        errs.append(np.concatenate([f.coefficient - coef, f.reference - ref]))
        ses.append(np.concatenate([f.coefficient_stderr, f.reference_stderr]))
        assert f.residual_rms == pytest.approx(1.0, rel=0.1)
    errs, ses = np.array(errs), np.array(ses)
    assert coverage_2sigma(errs, ses) >= 0.85
    assert np.all(ses[:, :3] < 1e-6)  # 1 count noise, 2000 samples, 800 counts span: well below 1.6e-5


def test_common_coefficient_over_axes():
    T, a, _, ref = simulate(7, coef=(2e-5, 2e-5, 2e-5))
    f = fit_temperature_coefficient(T, a, t_cal=T_CAL, common=True)
    assert f.coefficient.shape == (1,)
    assert abs(f.coefficient[0] - 2e-5) < 3 * f.coefficient_stderr[0]
    corrected = f.apply(a, T)
    assert np.allclose(corrected.mean(axis=0), ref, atol=0.2)


def test_one_temperature_is_refused():
    T, a, *_ = simulate(1)
    with pytest.raises(NavinterpError, match=r"indoor\.log: the temperature varies by only"):
        fit_temperature_coefficient(T[:1000], a[:1000], source="indoor.log")
