"""The smoother's gyro misalignment states (six cross-axis terms, `misalignment`; auto for the thesis
and consumer grades, not for vehicles nor with fixes at fewer than 3 times) against simulated truth:
a known misalignment is recovered within 3σ and the path is better with the states than without;
the MEMS and thesis-board rectangles (bench_accuracy's rows) are better with auto's default."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from simulated import max_horizontal_error, mems, read_back

from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets


@pytest.mark.parametrize("seed", [0, 1])
def test_gyro_misalignment_recovered_on_a_circle(seed):
    """The circle walk's turn about body z read 1 % by the x gyro and −0.8 % by the y gyro (m_xz,
    m_yz: a tilt rate while it turns, none at its rests; the MEMS model's own terms are 0.1°), fixes
    every 20 s: both are found within 3σ with σ below half the 1 % prior, and the path is better than
    without the states (0.46 and 0.40 m against 0.99 and 1.03 m, seeds 0 and 1)."""
    base = presets.scenario("circle", board="mems").gyroscope
    m = list(base.misalignment)  # xy xz yx yz zx zy
    m[1], m[3] = 0.01, -0.008
    res, rec, fixes = mems("circle", seed, 20.0, gyroscope=replace(base, misalignment=tuple(m)))
    on = interpolate(rec, fixes, "smoother", misalignment=True)
    off = interpolate(rec, fixes, "smoother", misalignment=False)
    assert any("gyro misalignment estimated" in n for n in on.notes)
    assert "gyro_misalignment_xz" not in off.parameters
    for name, truth in (("xz", 0.01), ("yz", -0.008)):
        p = on.parameters[f"gyro_misalignment_{name}"]
        assert abs(p.value - truth) < 3 * p.sigma and p.sigma < 0.5 * 0.01, (name, p.value, p.sigma)
    e_on, e_off = max_horizontal_error(on, res), max_horizontal_error(off, res)
    print(f"m_xz {on.parameters['gyro_misalignment_xz'].value:.4f}, m_yz "
          f"{on.parameters['gyro_misalignment_yz'].value:.4f}; path {e_on:.3f} m on, {e_off:.3f} m off")
    assert e_on < 0.7 * e_off, (e_on, e_off)


def test_thesis_rectangle_better_with_the_misalignment():
    """The thesis-board rectangle (bench_accuracy's row: 1 Hz GNSS of 2.5 m, outage 40–70 s), seeds
    0–4: auto turns the states on for the thesis grade (its hand-mounted gyros are 0.5° off), and
    the median of the per-seed max horizontal error is below 5.9 m (5.58 m with them, 6.13 m
    without, 2026-12-24)."""
    errors, without = [], []
    for seed in range(5):
        res, rec, fixes = read_back("rectangle", seed, "gnss.csv")
        sol = interpolate(rec, fixes, "smoother", declination_deg=3.0)
        assert any("gyro misalignment estimated" in n for n in sol.notes)
        errors.append(max_horizontal_error(sol, res))
        if seed == 3:  # the seed the states help most (3.98 → 2.55 m): the option's off switch works
            off = interpolate(rec, fixes, "smoother", declination_deg=3.0, misalignment=False)
            without.append(max_horizontal_error(off, res))
    print("per seed", np.round(errors, 2), "seed 3 without", np.round(without, 2))
    assert np.median(errors) < 5.9, errors
    assert without[0] > errors[3] + 0.5, (without, errors[3])


def test_mems_rectangle_better_with_the_misalignment():
    """The MEMS rectangle (bench_accuracy's row: a runner, exact fixes every 30 s), seeds 0–4: the
    MEMS triad's 0.1° cross-axis terms, estimated by default, bring the median of the per-seed max
    horizontal error below 0.45 m (0.345 m with them, 0.562 m without, free-strapdown 0.559 m)."""
    errors = []
    for seed in range(5):
        res, rec, fixes = mems("rectangle", seed, 30.0)
        sol = interpolate(rec, fixes, "smoother", declination_deg=3.0)
        assert any("gyro misalignment estimated" in n for n in sol.notes)
        errors.append(max_horizontal_error(sol, res))
    print("per seed", np.round(errors, 3))
    assert np.median(errors) < 0.45, errors


def test_auto_leaves_out_vehicles_and_two_fixes():
    """auto does not run the states for a vehicle (the car preset: 1 Hz GNSS at 10–20 m/s) nor for
    the thesis-board trolley loop's two fixes (start and end at one place); True runs them."""
    _, rec, fixes = read_back("car", 0, "gnss.csv")
    sol = interpolate(rec, fixes, "smoother")
    assert any("gyro misalignment not estimated: a vehicle" in n for n in sol.notes)
    assert not any(k.startswith("gyro_misalignment") for k in sol.parameters)
    _, rec, fixes = read_back("trolley", 0)
    sol = interpolate(rec, fixes, "smoother", declination_deg=3.0)
    assert any("fixes at 2 times cannot show it" in n for n in sol.notes)
    sol = interpolate(rec, fixes, "smoother", declination_deg=3.0, misalignment=True)
    assert "gyro_misalignment_xz" in sol.parameters


def test_misalignment_option_checked():
    _, rec, fixes = read_back("rectangle", 0, "gnss.csv")
    with pytest.raises(NavinterpError, match="misalignment must be True, False or 'auto'"):
        interpolate(rec, fixes, "smoother", misalignment="yes")
