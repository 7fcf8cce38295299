"""A fix may state a velocity (a trolley stopped at the mark: 0): the double-integration methods
take it as an equation, and with the equations outnumbering the unknowns a parallel board's
offset drift too; methods that cannot use it say so."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from simulated import read_back

import navinterp
from navinterp.estimate.methods import interpolate


@pytest.mark.parametrize("seed", [0, 5])
def test_stops_stated_at_the_marks_bring_the_trolley_within_20_cm(tmp_path, seed):
    """The level trolley (fixes at 0 s, 20 s at the far end, 40 s) stops at the far end and at the
    end. Stated as v = 0 there (through the generic fixes CSV's vx, vy, vz), the offset drift
    becomes observable: 20 seeds, median 0.224 → 0.089 m, worst 0.50 → 0.20 (bench_accuracy.py,
    the end's rest not assumed). The rest at the end alone, detected from its still last second,
    does nearly as well (0.092, worst 0.21)."""
    res, rec, fixes = read_back("trolley-line", seed)
    velocity = np.full((len(fixes), 3), np.nan)
    velocity[1:] = 0.0
    navinterp.export.write_fixes(replace(fixes, velocity=velocity), tmp_path / "stops.csv")
    stops = navinterp.read_fixes(tmp_path / "stops.csv")
    assert np.array_equal(np.isfinite(stops.velocity), np.isfinite(velocity))
    plain = interpolate(rec, fixes, "parallel-double", end_at_rest=False)
    stated = interpolate(rec, stops, "parallel-double", end_at_rest=False)
    detected = interpolate(rec, fixes, "parallel-double")  # the end's rest from the data
    err = {k: np.linalg.norm((s.position - res.truth.p)[:, :2], axis=1).max() for k, s in
           (("plain", plain), ("stated", stated), ("detected", detected))}
    # seed 0: 0.28 → 0.13 stated, 0.078 detected; seed 5: 0.41 → 0.075, 0.072
    assert err["stated"] < 0.2 and err["stated"] < 0.7 * err["plain"]
    assert err["detected"] < 0.2 and err["detected"] < 0.7 * err["plain"]
    assert detected.metadata["end_at_rest"] and not plain.metadata["end_at_rest"]
    assert any("ends at rest" in n for n in detected.notes)
    for sol in (stated, detected):
        assert "accel_offset_drift_x" in sol.parameters
    assert "accel_offset_drift_x" not in plain.parameters
    v = stated.metadata["velocity_residuals"]
    assert np.isnan(v[0]).all() and np.nanmax(np.abs(v[1:])) < 0.06  # m/s, the equations' 0.02 m/s std
    # the path's velocity at the stated stops is near zero
    at = np.searchsorted(rec.t, stops.t[1])
    assert np.abs(stated.velocity[at, :2]).max() < 0.06
    assert np.abs(detected.velocity[-1, :2]).max() < 0.03  # the end's rest: 0 ± 0.01 m/s


def test_rest_detected_at_either_end_only_where_the_board_is_still():
    """detect_rest looks at the first or the last second: the trolley stands at both ends; the
    thesis walker, cut out of the middle of the walk, is stepping at both ends of the cut."""
    from navinterp.estimate.fix_checks import detect_rest

    _, rec, _ = read_back("trolley-line", 0)
    assert detect_rest(rec, at="start") and detect_rest(rec, at="end")
    _, walk_rec, _ = read_back("thesis-walk", 0)
    assert detect_rest(walk_rec, at="start") and detect_rest(walk_rec, at="end")  # stands at start and end
    middle = walk_rec.between(6.0, 12.0)
    assert not detect_rest(middle, at="start") and not detect_rest(middle, at="end")
    with pytest.raises(ValueError, match="'start' or 'end'"):
        detect_rest(rec, at="middle")


def test_a_method_without_fix_velocities_says_so():
    _, rec, fixes = read_back("trolley-line", 0)
    velocity = np.full((len(fixes), 3), np.nan)
    velocity[1] = 0.0
    sol = interpolate(rec, replace(fixes, velocity=velocity), "straight-line")
    assert any("1 fixes state a velocity; straight-line does not use fix velocities" in n for n in sol.notes)
