"""Double integration with the calibration solved from the fixes, against simulated truth with
known sensor errors, and its refusals (too few fixes, degenerate geometry)."""

from __future__ import annotations

import numpy as np
import pytest
from simulated import read_back

import navinterp
from navinterp import Channel, Fixes, Recording
from navinterp.estimate import DoubleIntegration, Options, TooFewFixesError


@pytest.fixture(scope="module")
def thesis_walk():
    return read_back("thesis-walk", 3)


@pytest.fixture(scope="module")
def trolley_line():
    return read_back("trolley-line", 2)


def test_free_double_with_true_attitude_meets_the_thesis_target(thesis_walk):
    res, rec, fixes = thesis_walk
    sol = DoubleIntegration("free-double").fit(rec, fixes, attitude=res.truth.q)
    err = np.linalg.norm(sol.position - res.truth.p, axis=1)
    # the thesis's own result peaked at 30 m for this 10 m walk; the issue asks for <= 1 m
    assert err.max() < 1.0
    # the fixes are not hit exactly: body z's prior-held scale reaches the horizontal axes through
    # the tilt, and the zero-velocity pseudo-fixes of the walker's rests compete with them; all
    # residuals stay within 2 σ of the fixes' 5 cm
    assert np.abs(sol.residuals[:, :2]).max() < 0.1
    # along-track scale: mostly from the fixes (the segment biases share their information)
    assert sol.parameters["scale_x"].information > 0.8
    assert sol.parameters["scale_z"].source == "prior"
    assert any("scale_z" in n for n in sol.notes)
    # the uncertainty is reported per sample, smallest at the fixes
    k = np.searchsorted(rec.t, 16.0)
    assert sol.position_sigma[k, 0] < sol.position_sigma[k // 2, 0]
    assert np.all(np.isfinite(sol.position_sigma)) and np.all(sol.position_sigma > 0)


def test_parallel_board_on_a_level_trolley(trolley_line):
    res, rec, fixes = trolley_line
    sol = DoubleIntegration("parallel-double").fit(rec, fixes)
    # along x the start position, scale and offset are exactly determined by the 3 fixes: the path
    # passes through them (up to the start-at-rest prior's pull)
    assert np.abs(sol.residuals[:, 0]).max() < 1e-3
    assert sol.parameters["scale_x"].source == "fixes"
    # nothing moves along y: its scale cannot be determined and comes from the prior
    assert sol.parameters["scale_y"].source == "prior"
    err = np.abs(sol.position - res.truth.p)
    assert err[:, 0].max() < 0.2
    assert np.linalg.norm(err[:, :2], axis=1).max() < 0.3


def test_ongoing_calibration_equals_batch_without_forgetting(thesis_walk):
    _, rec, fixes = thesis_walk
    di = DoubleIntegration("parallel-double")
    sol = di.fit(rec, fixes)
    hist = di.ongoing(rec, fixes, forgetting=1.0)
    # one fix cannot determine an offset; two can, with the scale and start velocity held by priors
    assert hist[0]["x"] is None and hist[1]["x"] is not None
    keep = [i for i, n in enumerate(sol.parameter_names) if n in hist[-1]["names"]]
    x_batch = np.array(sol.metadata["x"])[keep]
    # information form (normal equations) vs SVD of the stacked system: equal to the conditioning
    np.testing.assert_allclose(hist[-1]["x"], x_batch, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(hist[-1]["covariance"], sol.covariance[np.ix_(keep, keep)], rtol=1e-6, atol=1e-12)
    # forgetting old fixes changes the estimate
    hist_f = di.ongoing(rec, fixes, forgetting=0.5)
    assert not np.allclose(hist_f[-1]["x"], hist[-1]["x"])


def test_too_few_fixes_say_what_is_missing(thesis_walk):
    _, rec, fixes = thesis_walk
    two = fixes.select([0, 2])
    with pytest.raises(TooFewFixesError, match=r"axis x has 2 \(0 s, 37\.98\d* s\): add 1 more"):
        DoubleIntegration("parallel-double").fit(rec, two)
    # not starting at rest: a fourth time is needed
    with pytest.raises(TooFewFixesError, match=r"4 or more distinct times.*start velocity"):
        DoubleIntegration("parallel-double", Options(start_at_rest=False)).fit(rec, fixes)


def test_fixes_at_one_instant_are_refused(thesis_walk):
    _, rec, _ = thesis_walk
    same = Fixes(t=[10.0, 10.0 + 1e-9, 10.0 + 2e-9], position=np.zeros((3, 3)))
    # (without the walker's zero-velocity pseudo-fixes and the rest at the end, which would determine the offsets)
    with pytest.raises(TooFewFixesError, match="do not determine"):
        DoubleIntegration("parallel-double", Options(zero_velocity=False, end_at_rest=False)).fit(rec, same)
    outside = Fixes(t=[0.0, 16.0, 50.0], position=np.zeros((3, 3)))
    with pytest.raises(navinterp.NavinterpError, match=r"1 fixes lie outside the recording .*50\.000 s"):
        DoubleIntegration("parallel-double").fit(rec, outside)


def test_raw_count_sized_offsets_over_37_hours_lose_no_precision():
    """DIGEST error 3: an offset of raw-count size (2000 × 0.07 m/s²) summed over 37 hours. The
    estimator centers the data, so the path through 5 fixes is recovered to the millimetre."""
    dt = 0.5
    t = np.arange(0.0, 37 * 3600.0, dt)
    w = 2 * np.pi / 3600.0  # one slow oscillation an hour, 100 m amplitude on x
    truth_x = 100.0 * np.sin(w * t)
    acc_true = -100.0 * w**2 * np.sin(w * t)
    scale, offset = 1.02, 140.0
    a = np.zeros((len(t), 3))
    a[:, 0] = acc_true / scale + offset
    a[:, 1] = 0.3
    a[:, 2] = 9.80665
    rec = Recording(t, {"accelerometer": Channel("accelerometer", a, "m/s^2", ("x", "y", "z"))})
    ft = np.array([0.0, 9.3 * 3600, 17.1 * 3600, 26.0 * 3600, t[-1]])
    pos = np.column_stack([100.0 * np.sin(w * ft), np.full(5, np.nan), np.full(5, np.nan)])
    fixes = Fixes(t=ft, position=pos, sigma=np.full((5, 3), 1e-3))
    # moving at both ends, however still its smooth last second looks
    sol = DoubleIntegration("parallel-double", Options(start_at_rest=False, end_at_rest=False)).fit(rec, fixes)
    assert sol.parameters["offset_x"].value == pytest.approx(offset, abs=1e-9)
    assert sol.parameters["scale_x"].value == pytest.approx(scale, rel=1e-6)
    err = np.abs(sol.position[:, 0] - truth_x)
    assert err.max() < 1e-3
    assert np.isnan(sol.position[:, 1]).all()  # no fix gives y: not estimated


def test_still_periods_and_zero_velocity():
    from navinterp.estimate.stillness import still_intervals

    res, rec, fixes = read_back("thesis-walk", 1)
    intervals = still_intervals(rec)
    # the walker stands 0-3 s and 35-38 s; turning round at 15-17 s is rotation, not stillness
    assert len(intervals) == 2
    assert intervals[0][0] == 0.0 and 3.0 <= intervals[0][1] < 3.5
    assert 34.5 < intervals[1][0] <= 35.0
    assert len(still_intervals(rec, gyro_std_rad_s=None)) == 3  # the accelerometer alone sees the turn too
    opts = [Options(zero_velocity=False),
            Options(zero_velocity=True, zero_velocity_while_turning=False, segment_bias=False),
            Options(segment_bias=False),
            Options()]
    sols = [DoubleIntegration("free-double", o).fit(rec, fixes, attitude=res.truth.q) for o in opts]
    err = [np.linalg.norm((s.position - res.truth.p)[:, :2], axis=1).max() for s in sols]
    # measured 0.51 m without, 0.28 m with v = 0 at the rests, 0.16 m with the turn on the spot as
    # well, 0.08 m with a navigation-frame acceleration bias per moving segment (the defaults for a
    # recording with walking steps)
    assert err[3] < 0.1 < err[2] < 0.2 < err[1] < 0.35 < err[0]
    assert any("moving segments between rests" in n for n in sols[3].notes)
    assert sum(n.startswith("accel_bias_seg") for n in sols[3].parameters) == 4  # 2 segments × x, y
    assert any("zero velocity stated at" in n and "walking steps" in n for n in sols[3].notes)


def test_a_smooth_trolley_looks_still_so_zero_velocity_needs_walking(trolley_line, thesis_walk):
    from navinterp.estimate.stillness import still_intervals, walking

    _, rec, fixes = trolley_line
    (a, b), = still_intervals(rec)
    assert b - a > 39.0  # accelerometer and gyro alone cannot tell smooth rolling from rest
    # so zero velocity is stated only where the recording shows walking steps
    assert not walking(rec) and walking(thesis_walk[1])
    sol = DoubleIntegration("parallel-double").fit(rec, fixes)
    assert not any("zero velocity" in n for n in sol.notes)
