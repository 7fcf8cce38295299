"""The pdr method: steps detected and their Weinberg lengths calibrated per walker from the fixes,
on the simulator's walker presets (truth known), through the method contract; auto's robust
cross-validation score."""

from __future__ import annotations

import numpy as np
import pytest
from simulated import read_back

import navinterp
from navinterp.estimate.methods import candidates, cv_score, interpolate


def _walker(name):
    """The walker preset `name` at seed 0, read back from its imu.csv, with its fixes as simulated."""
    res, rec, _ = read_back(name, 0)
    return res, rec, res.fixes[0][1]


def test_pdr_on_a_simulated_walker():
    res, rec, fixes = _walker("walker-a-hand")  # 1.8 steps/s of 0.70 m, a fix every 30 s
    sol = interpolate(rec, fixes, "pdr", pdr_heading="gyro")
    err = np.hypot(*(sol.position[:, :2] - res.truth.p[:, :2]).T)
    # measured: median 0.07 m, p90 0.18 m, worst 0.30 m (straight lines: 5.6 / 11.2 / 15.5 m)
    assert np.percentile(err, 90) < 0.4 and err.max() < 0.6
    steps = sol.metadata["steps"]
    walking_s = 300.0 - 4.0 - 1.5
    assert len(steps["t_peak_s"]) == pytest.approx(1.8 * walking_s, rel=0.05)
    assert np.median(steps["length_m"]) == pytest.approx(0.70, rel=0.05)
    assert not any("not a walker's" in n for n in sol.notes)


def test_pdr_warns_where_the_steps_are_not_a_walkers(datasets):
    """The rtklib drive (a car): its vibration passes for 10 steps of 4.3 m at 0.21 steps/s, and
    pdr's path runs 310 m off in a 30 s outage with σ 7–9 m. pdr says its model does not hold."""
    folder = datasets / "rtklib-gnss-imu" / "drive_0708"
    rec = navinterp.read(folder / "imu_1934.csv").recording
    fixes = navinterp.read_fixes(folder / "gnss_1934_sf.pos", recording=rec)
    fixes = fixes.select((fixes.t >= rec.t[0]) & (fixes.t <= rec.t[-1]))
    sol = interpolate(rec, fixes, "pdr", history=False)
    warned = [n for n in sol.notes if "not a walker's" in n]
    assert len(warned) == 1 and warned[0].startswith("warning:")
    assert np.median(sol.metadata["steps"]["length_m"]) > 1.5
    assert any("steps detected" in n for n in sol.notes)
    # the U-turns make out-and-back segments: those are stated, not rotated
    assert all(s["choice"] in ("rotated and scaled", "prior rotation and scale, misfit spread linearly")
               for s in sol.metadata["segments"])


def test_steps_of_a_swinging_phone_and_the_fused_heading():
    """Swinging in the hand, the arm's swing (half the cadence) dominates the accelerometer norm: its
    peaks are strides. The vertical specific force has the steps. The fused heading (gyro, its drift
    taken out by the magnetometer in the levelled gyro frame) follows the truth to a few degrees."""
    from navinterp.attitude import orient
    from navinterp.estimate.baselines import heading_from_attitude
    from navinterp.estimate.pedestrian import detect_steps, fused_heading

    res, rec, _ = _walker("walker-b-swinging")  # 2.0 steps/s
    q = orient(rec, use_magnetometer=False).q
    expected = 2.0 * (300.0 - 4.0 - 1.5)
    assert len(detect_steps(rec).t_peak) < 0.6 * expected  # the norm: strides, and some missed
    assert len(detect_steps(rec, attitude=q).t_peak) == pytest.approx(expected, rel=0.01)
    psi, _, note = fused_heading(rec, q, 0, res.scenario.magnetometer.earth.declination_deg, 20.0)
    err = np.degrees(np.angle(np.exp(1j * (psi - heading_from_attitude(res.truth.q)))))
    # measured: |error| median 1.5°, p90 3.5° (the gyro alone, 0 at the start: 2.0° / 6.5°, its offset
    # unknown to it; the attitude filter with the magnetometer: p90 16° on the walker in the hand)
    assert np.percentile(np.abs(err), 50) < 2.5 and np.percentile(np.abs(err), 90) < 5.0
    assert "drift taken out by the magnetometer" in note


def test_pdr_requirements_and_candidates():
    _, rec, fixes = _walker("walker-c-pocket")
    c = candidates(rec)
    assert "pdr" in c and "pdr (gyro heading)" in c and "fit-tracks (1 m/s)" in c
    with pytest.raises(navinterp.NavinterpError, match="pdr needs fixes with both x and y at 2"):
        interpolate(rec, fixes.select(slice(0, 1)), "pdr")
    with pytest.raises(navinterp.NavinterpError, match="pdr_heading must be one of"):
        interpolate(rec, fixes, "pdr", pdr_heading="compass")


def test_cv_score_sees_the_blow_up_the_median_hides():
    spacing = np.full(10, 5.0)
    steady = np.full(10, 0.6)
    one_bad = np.array([0.4] * 9 + [30.0])  # median 0.4, but 25 m beyond the fixes' 5 m spacing once
    assert np.median(one_bad) < np.median(steady)
    assert cv_score(steady, spacing) == pytest.approx(0.6)
    assert cv_score(one_bad, spacing) > 25.0 > cv_score(steady, spacing)
