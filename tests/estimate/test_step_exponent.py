"""pdr's step length exponent, calibrated per walker from the fixes (`pedestrian.calibrate_exponent`):
on a synthetic walk whose step lengths follow a known power of the bounce, and on the real
ms-indoor walks (every other waypoint a fix, the median error at the others; issue 15)."""

from __future__ import annotations

import numpy as np
import pytest
from ms_indoor import median_withheld, split

from navinterp.estimate.baselines import dead_reckon
from navinterp.estimate.methods import interpolate
from navinterp.estimate.pedestrian import WEINBERG_EXPONENT, Steps, _step_speed, calibrate_exponent

WALKS = ["site1_F1_5dd9ef979191710006b57086.txt", "site1_F1_5dd9efa7c5b77e0006b17367.txt"]


def _synthetic(true_exponent: float, amplitudes, seconds_per_leg: float = 10.0):
    """A walk of legs at right angles, 2 steps/s, every step of a leg with the same bounce
    `amplitudes[k]` (m/s²) and the true length 0.4 m × bounce^true_exponent; a fix at the end of
    every leg, on the true path. Returns t, the detected steps (lengths not yet chosen), the heading
    and the fixes (times, positions)."""
    dt = 0.02
    n_leg = len(amplitudes)
    t = np.arange(0.0, n_leg * seconds_per_leg + 1.0, dt)
    peaks = np.arange(0, len(t) - 1, 25)  # a step every 0.5 s
    start, end = peaks[:-1], peaks[1:]
    leg = np.minimum((t[start] // seconds_per_leg).astype(int), n_leg - 1)
    amplitude = np.asarray(amplitudes, float)[leg]
    heading = (np.pi / 2) * np.minimum(t // seconds_per_leg, n_leg - 1) % (2 * np.pi)
    truth = dead_reckon(t, _step_speed(t, start, end, 0.4 * amplitude**true_exponent), heading)
    steps = Steps(t[peaks], start, end, np.ones(len(start)), np.zeros(len(t)), amplitude)
    ft = np.arange(n_leg + 1) * seconds_per_leg
    F = np.column_stack([np.interp(ft, t, truth[:, 0]), np.interp(ft, t, truth[:, 1])])
    return t, steps, heading, ft, F


@pytest.mark.parametrize("true_exponent", [0.25, 0.5, 0.75])
def test_the_exponent_of_a_synthetic_walker_is_found(true_exponent):
    t, steps, heading, ft, F = _synthetic(true_exponent, [1.5, 3.0, 6.0, 2.0, 4.0, 8.0])
    p, note = calibrate_exponent(t, steps, heading, ft, F)
    assert p == true_exponent, note
    assert "calibrated from the fixes" in note


def test_weinberg_where_the_fixes_cannot_tell():
    # one bounce throughout: every exponent scales all steps alike, the segments agree under any
    t, steps, heading, ft, F = _synthetic(0.5, [3.0] * 6)
    assert calibrate_exponent(t, steps, heading, ft, F)[0] == WEINBERG_EXPONENT
    # three segments are too few to calibrate it
    t, steps, heading, ft, F = _synthetic(0.75, [1.5, 3.0, 6.0])
    p, note = calibrate_exponent(t, steps, heading, ft, F)
    assert p == WEINBERG_EXPONENT and "fewer than 4" in note



@pytest.mark.parametrize("parity", [0, 1])
def test_ms_indoor_stop_and_go_walk_calibrates_its_exponent(datasets, parity):
    """5dd9efa7 stops at most waypoints and turns there; its short legs between two stops have
    short steps (0.33–0.44 m per Weinberg unit against 0.47–0.49 on its long legs) which the bounce
    tells only weakly under Weinberg's ¼. The kept fixes of either split calibrate ½. Measured
    median at the withheld waypoints, pdr / pdr (gyro heading), ¼ → ½: split 0 0.43 / 0.41 →
    0.32 / 0.31, split 1 0.73 / 0.68 → 0.45 / 0.43; auto 0.31 and 0.43 (with the similarity
    continuous along the path; with one per segment, as when the exponent came: split 0 0.34 / 0.40
    → 0.33 / 0.38, split 1 0.64 / 0.56 → 0.42 / 0.36)."""
    r, use, held = split(datasets, WALKS[1], parity)
    fixed = interpolate(r, use, "pdr", weinberg_exponent=WEINBERG_EXPONENT)
    sol = interpolate(r, use, "pdr")
    assert sol.metadata["steps"]["exponent"] == 0.5
    assert fixed.metadata["steps"]["exponent"] == WEINBERG_EXPONENT
    assert median_withheld(sol, held) < 0.46
    if parity == 1:
        assert median_withheld(fixed, held) > 0.6  # 0.64 with ¼
    auto = interpolate(r, use, "auto")
    assert auto.method.startswith("pdr"), auto.method
    assert median_withheld(auto, held) <= 0.45


@pytest.mark.parametrize("parity", [0, 1])
def test_ms_indoor_steady_walk_keeps_weinberg(datasets, parity):
    """5dd9ef97 walks on through most waypoints at an even pace: its segments agree as well under ¼
    as under any other exponent (spread of the log scale 0.031–0.053), so ¼ stays."""
    r, use, _ = split(datasets, WALKS[0], parity)
    sol = interpolate(r, use, "pdr")
    assert sol.metadata["steps"]["exponent"] == WEINBERG_EXPONENT
    assert any("step length exponent 0.25 calibrated" in n for n in sol.notes)
