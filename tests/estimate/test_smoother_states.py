"""The smoother's optional error states (scale factors, temperature coefficients of the biases)
against simulated truth: a known error is recovered within 3σ and the path is better with the
state than without it."""

from __future__ import annotations

from dataclasses import replace

import pytest
from simulated import max_horizontal_error, mems

from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets
from navinterp.sim.temperature import Ramp


@pytest.mark.parametrize("seed", [0, 1])
def test_gyro_scale_factor_recovered_on_a_figure_eight(seed):
    """A figure-eight (a turn of +2π, then one of −2π about body z: a constant turn rate would make
    a scale error look like a bias) with a 1.5 % gyro z scale error (the MEMS model's own is
    0.2 %), fixes every 10 s: the z scale factor is found within 3σ (σ well below the 1 % prior)
    and the path is better than with the scale factors off."""
    base = presets.scenario("figure-eight", board="mems").gyroscope
    res, rec, fixes = mems("figure-eight", seed, 10.0,
                           gyroscope=replace(base, scale_error=(0.002, -0.002, 0.015)))
    on = interpolate(rec, fixes, "smoother", scale_factors=True, temperature_coefficients=False)
    off = interpolate(rec, fixes, "smoother", scale_factors=False, temperature_coefficients=False)
    p = on.parameters["gyro_scale_z"]
    assert abs(p.value - 0.015) < 3 * p.sigma, (p.value, p.sigma)
    assert p.sigma < 0.3 * 0.01, p.sigma  # the consumer grade's prior: 1 %
    assert "gyro_scale_z" not in off.parameters
    e_on, e_off = max_horizontal_error(on, res), max_horizontal_error(off, res)
    print(f"gyro z scale {p.value:.4f} ± {p.sigma:.4f}; path {e_on:.3f} m on, {e_off:.3f} m off")
    assert e_on < 0.7 * e_off, (e_on, e_off)
    assert any("scale factors estimated" in n for n in on.notes)


def test_temperature_coefficients_recovered_under_a_ramp():
    """The circle walk while the board cools from 35 to 20 °C, with a gyro z bias coefficient of
    6e-4 rad/s/K and an accelerometer z one of 3e-3 m/s²/K (a few times the MEMS model's), fixes
    every 20 s: auto turns the coefficients on (the channel spans 15 °C), both are found within
    3σ with σ well below the prior, and the path is better than with them off (the 15 states'
    bias random walk cannot follow a 0.045 m/s² drift between fixes 20 s apart)."""
    sc = presets.scenario("circle", board="mems")
    duration = float(sc.trajectory.duration)
    gyro = replace(sc.gyroscope, bias_tc=(0.0, 0.0, 6e-4))
    accel = replace(sc.accelerometer, bias_tc=(0.0, 0.0, 3e-3))
    res, rec, fixes = mems("circle", 0, 20.0, gyroscope=gyro, accelerometer=accel,
                           temperature=Ramp(35.0, 20.0, 0.0, duration))
    assert "temperature" in rec
    on = interpolate(rec, fixes, "smoother", scale_factors=False)
    off = interpolate(rec, fixes, "smoother", scale_factors=False, temperature_coefficients=False)
    assert any("temperature coefficients of the biases estimated" in n for n in on.notes)
    g, a = on.parameters["gyro_temperature_z"], on.parameters["accel_temperature_z"]
    assert abs(g.value - 6e-4) < 3 * g.sigma and g.sigma < 0.3 * 5e-4, (g.value, g.sigma)
    assert abs(a.value - 3e-3) < 3 * a.sigma and a.sigma < 0.3 * 5e-3, (a.value, a.sigma)
    print(f"gyro z {g.value:.3g} ± {g.sigma:.2g} rad/s/K, accel z {a.value:.3g} ± {a.sigma:.2g} m/s²/K; "
          f"path {max_horizontal_error(on, res):.3f} m on, {max_horizontal_error(off, res):.3f} m off")
    e_on, e_off = max_horizontal_error(on, res), max_horizontal_error(off, res)
    assert e_on < 0.3 * e_off, (e_on, e_off)


def test_auto_rules_and_bad_options():
    """auto: scale factors for the thesis board, not for a MEMS IMU; the gyro misalignment for both
    but the industrial grade; the temperature coefficients not for a constant temperature. Bad values
    and a missing channel are named."""
    _, rec, fixes = mems("thesis-walk-mems", 0, 16.0)
    sol = interpolate(rec, fixes, "smoother")
    assert not any(k.startswith(("gyro_scale", "accel_temperature")) for k in sol.parameters)
    assert sol.metadata["epoch_sigma"].shape[1] == 21  # the consumer grade's gyro misalignment
    assert "gyro_misalignment_xy" in sol.parameters
    sol = interpolate(rec, fixes, "smoother", imu_grade="industrial")
    assert sol.metadata["epoch_sigma"].shape[1] == 15
    sol = interpolate(rec, fixes, "smoother", imu_grade="thesis", temperature_coefficients=True)
    assert sol.metadata["epoch_sigma"].shape[1] == 33  # and the thesis grade's gyro misalignment
    assert "accel_scale_x" in sol.parameters and "gyro_temperature_z" in sol.parameters
    assert "gyro_misalignment_zy" in sol.parameters
    sol = interpolate(rec, fixes, "smoother", imu_grade="thesis", temperature_coefficients=True, misalignment=False)
    assert sol.metadata["epoch_sigma"].shape[1] == 27
    assert not any(k.startswith("gyro_misalignment") for k in sol.parameters)
    with pytest.raises(NavinterpError, match="scale_factors must be True, False or 'auto'"):
        interpolate(rec, fixes, "smoother", scale_factors="yes")
    del rec.channels["temperature"]
    with pytest.raises(NavinterpError, match="no temperature channel"):
        interpolate(rec, fixes, "smoother", temperature_coefficients=True)
