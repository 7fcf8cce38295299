"""pdr's σ: its segments' similarity error carried along the path, and the unmodelled random walks
(`pedestrian.similarity_sigma`, `uncertainty.UNMODELLED["…"]["pdr"]`), on simulated truth."""

from __future__ import annotations

import numpy as np
import pytest
from simulated import read_back

from navinterp.estimate.methods import interpolate
from navinterp.estimate.pedestrian import UNDETERMINED_SIGMA, similarity_sigma
from navinterp.estimate.segment_similarity import SimilarityOptions
from navinterp.estimate.uncertainty import coverage


@pytest.mark.parametrize("heading", ["fused", "gyro"])
def test_pdr_sigma_covers_a_walker_it_was_not_calibrated_on(heading):
    # walker-c-swinging (a phone swinging in the hand, fixes every 30 s) at seed 21: neither the
    # benchmark's seeds 0–19 nor the calibration's 1000–1002. Before this σ (the fixes' σ and the
    # random walk from the segment misfits alone) the truth was within 3σ on 74.2 % (fused) and
    # 67.4 % (gyro) of the samples, NEES x, y 6.6 / 6.1 and 12.6 / 9.0; now 97.8 % and 97.5 %,
    # NEES 0.8–1.0
    res, rec, fixes = read_back("walker-c-swinging", 21)
    sol = interpolate(rec, fixes, "pdr", history=False, pdr_heading=heading)
    c = coverage((sol.position - res.truth.p)[:, :2], sol.position_sigma[:, :2])
    assert c["within_3"] >= 0.95, c
    assert all(0.5 <= v <= 2.0 for v in c["nees"]), c  # honest, not merely large
    assert "σ holds the segments' rotation and scale errors" in " ".join(sol.notes)
    assert "σ includes what the model leaves out (consumer IMU" in " ".join(sol.notes)
    # σ grows from a fix: the fix's σ (5 cm) there, then more with every second walked from it
    t_fix = fixes.t[1]
    s = [np.interp(t_fix + dt, sol.t, sol.position_sigma[:, 0]) for dt in (0.0, 2.0, 5.0, 10.0)]
    assert s[0] < 0.08, s
    assert s[0] < s[1] < s[2] < s[3] and s[3] > 3 * s[0], s


def test_similarity_sigma_is_the_relative_error_times_the_deviation_from_the_chord():
    # a semicircle of radius 10 m from (0, 0) to (20, 0) walked at constant speed: the deviation from
    # the chord at the fraction walked u is |(10 − 10cos πu, 10 sin πu) − (20u, 0)|
    t = np.linspace(0.0, 30.0, 3001)
    u = t / 30.0
    pos = np.column_stack([10 - 10 * np.cos(np.pi * u), 10 * np.sin(np.pi * u)])
    walked = np.pi * 10 * u
    ft, F = np.array([0.0, 30.0]), np.array([[0.0, 0.0], [20.0, 0.0]])
    dev = np.hypot(pos[:, 0] - 20 * u, pos[:, 1])
    o = SimilarityOptions(prior_sigma=0.3)
    # no segment determines its similarity: the fallback's σ
    s = similarity_sigma(t, pos, walked, ft, F, np.array([0.05]), np.array([False]), False, o)
    np.testing.assert_allclose(s, UNDETERMINED_SIGMA * dev, atol=1e-6)
    # taking the others' prior: τ
    s = similarity_sigma(t, pos, walked, ft, F, np.array([0.05]), np.array([False]), True, o)
    np.testing.assert_allclose(s, 0.3 * dev, atol=1e-6)
    # determined by its chord of 20 m between fixes of σ 0.05 m: the ridge posterior, ≈ 0.05 / 20
    s = similarity_sigma(t, pos, walked, ft, F, np.array([0.05]), np.array([True]), True, o)
    rel = 1 / np.sqrt((20 / 0.05) ** 2 + 1 / 0.3**2)
    np.testing.assert_allclose(s, rel * dev, atol=1e-9)
    assert s[0] == 0.0 and abs(s[-1]) < 1e-9 and s.max() == pytest.approx(rel * dev.max())
