"""Offline attitude (orient(smooth=True)): still-period aiding and forward-backward smoothing against
the simulator's truth, and what it does to free/double integration with fixes at 0 s, 16 s and the end.

Measured (seed 0; degrees RMS / max; filter → smoothed):
thesis-walk (board log)  tilt 1.78/3.23 → 1.42/1.83, heading 3.49/6.14 → 2.20/5.64, free-double max 27.3 → 4.34 m
thesis-walk-mems         tilt 1.22/1.81 → 1.26/1.54, heading 2.05/3.18 → 1.61/3.11, free-double max 15.0 → 1.89 m
circle                   tilt 1.17/2.24 → 2.05/2.68, heading 1.24/2.03 → 1.51/3.60  (worse: 52 s gyro-only)
stairs                   tilt 1.90/4.17 → 1.31/1.54, heading 4.49/7.14 → 2.30/4.79
"""

from __future__ import annotations

import numpy as np
import pytest

from navinterp.attitude import orient
from navinterp.attitude.smoother import segments, still_masks
from navinterp.attitude.tilt import attitude_errors
from navinterp.estimate.double_integration import DoubleIntegration, Options

from .test_attitude import ZURICH, _sim, _true_bias


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return {n: _sim(n, tmp_path_factory) for n in ("thesis-walk", "thesis-walk-mems", "circle", "stairs")}


# name: (smoothed tilt rms, tilt max, heading rms, heading max) bounds; measured in the module text
BOUNDS = {
    "thesis-walk": (1.6, 2.1, 2.5, 6.2),
    "thesis-walk-mems": (1.4, 1.75, 1.85, 3.5),
    "circle": (2.3, 3.0, 1.75, 4.0),
    "stairs": (1.5, 1.8, 2.6, 5.3),
}


@pytest.mark.parametrize("name", list(BOUNDS))
def test_smoothed_attitude_against_truth(name, runs):
    res, rec = runs[name]
    est = orient(rec, options=ZURICH, smooth=True)
    base = orient(rec, options=ZURICH)
    s = attitude_errors(est.q, res.truth.q).summary()
    b = attitude_errors(base.q, res.truth.q).summary()
    tr, tm, hr, hm = BOUNDS[name]
    assert s["tilt_rms_deg"] < tr and s["tilt_max_deg"] < tm, s
    assert s["heading_rms_deg"] < hr and s["heading_max_deg"] < hm, s
    if name != "circle":  # the smoother's tilt max beats the filter's wherever it stands still between legs
        assert s["tilt_max_deg"] < b["tilt_max_deg"] - 0.25, (s, b)
        assert s["heading_rms_deg"] < b["heading_rms_deg"] - 0.4, (s, b)
    else:  # two laps with no stop: gyro-only for 52 s, worse than the filter — why smoothing is not the default
        assert s["tilt_rms_deg"] > b["tilt_rms_deg"] + 0.5, (s, b)
    assert est.smoothed is not None and est.q.shape == base.q.shape
    np.testing.assert_allclose(np.linalg.norm(est.q, axis=1), 1.0, atol=1e-12)


def test_still_periods_and_offsets(runs):
    res, rec = runs["thesis-walk-mems"]
    t, w, a = rec.t, rec["gyroscope"].data, rec["accelerometer"].data
    acc_still, still = still_masks(t, w, a)
    # standing 0-3 s and 35-38 s; turning in place 15-17 s: |a| steady, the rate not
    # (the 0.2 s pauses either side of the turn are flagged too, but are shorter than min_still_s = 0.3 s)
    segs = [(t[i], t[j - 1]) for i, j in segments(still) if t[j - 1] - t[i] >= 0.3]
    assert len(segments(still)) == 4 and len(segs) == 2, segs
    assert segs[0][0] == 0.0 and 3.0 < segs[0][1] < 3.5 and 34.5 < segs[1][0] < 35.0, segs
    turn = (t > 15.3) & (t < 16.7)
    assert acc_still[turn].all() and not still[turn].any()
    moving = ((t > 4) & (t < 14)) | ((t > 18) & (t < 34))
    assert not acc_still[moving].any()
    est = orient(rec, options=ZURICH, smooth=True)
    knots = est.smoothed.offset_knots
    truth = _true_bias(res)
    for tk, off in knots:  # the tilt-corrected offset at each rest, within 1e-3 rad/s of the simulated one
        k = np.searchsorted(t, tk)
        assert np.all(np.abs(off - truth[k]) < 1e-3), (tk, off, truth[k])
    # the blend: forward pass right after the first rest, backward right before the last
    wb = est.smoothed.weight_backward
    assert wb[np.searchsorted(t, 3.6)] < 0.1 and wb[np.searchsorted(t, 34.4)] > 0.9


def test_free_double_integration_with_smoothed_attitude(runs):
    """Measured max position error 4.34 m (thesis board) and 1.89 m (MEMS), from 27.3 m / 15.0 m with
    the filter; the project's targets (1.0 m / 0.3 m) are NOT met. The tilt is pulled to the
    accelerometer at the rests and the turn-round, the gyro carries it between; what is left is
    the gyro's error over the 12-16 s legs that a linear forward/backward blend does not cancel
    (offset varying within the leg, scale factor and misalignment during the 180° turn)."""
    for name, bound, was in (("thesis-walk", 5.0, 20.0), ("thesis-walk-mems", 2.2, 12.0)):
        res, rec = runs[name]
        fx = res.fixes[0][1]
        err = {}
        for smooth in (False, True):
            q = orient(rec, options=ZURICH, smooth=smooth).q
            # the attitude alone: without the zero-velocity pseudo-fixes the estimator adds for walkers
            sol = DoubleIntegration("free-double", Options(zero_velocity=False)).fit(rec, fx, attitude=q)
            err[smooth] = np.linalg.norm(sol.position - res.truth.p, axis=1).max()
        assert err[True] < bound and err[False] > was, (name, err)
