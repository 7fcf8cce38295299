"""A fix may state a velocity (a trolley stopped at the mark: 0): the double-integration methods
take it as an equation, and with the equations outnumbering the unknowns a parallel board's
offset drift too; methods that cannot use it say so."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import navinterp
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets


def _trolley(tmp_path, seed):
    sc = presets.scenario("trolley-line")
    res = presets.run(sc, seed=seed)
    presets.write(res, tmp_path)
    rec = navinterp.read(tmp_path / "board.log", rate=sc.rate_hz).recording
    fixes = navinterp.read_fixes(tmp_path / "fixes.csv")
    return res, rec, fixes


@pytest.mark.parametrize("seed", [0, 5])
def test_stops_stated_at_the_marks_bring_the_trolley_within_20_cm(tmp_path, seed):
    """The level trolley (fixes at 0 s, 20 s at the far end, 40 s) stops at the far end and at the
    end. Stated as v = 0 there (through the generic fixes CSV's vx, vy, vz), the offset drift
    becomes observable: 20 seeds, median 0.224 → 0.089 m, worst 0.50 → 0.20 (bench_accuracy.py)."""
    res, rec, fixes = _trolley(tmp_path, seed)
    velocity = np.full((len(fixes), 3), np.nan)
    velocity[1:] = 0.0
    navinterp.export.write_fixes(replace(fixes, velocity=velocity), tmp_path / "stops.csv")
    stops = navinterp.read_fixes(tmp_path / "stops.csv")
    assert np.array_equal(np.isfinite(stops.velocity), np.isfinite(velocity))
    plain = interpolate(rec, fixes, "parallel-double")
    stated = interpolate(rec, stops, "parallel-double")
    err = {k: np.linalg.norm((s.position - res.truth.p)[:, :2], axis=1).max() for k, s in
           (("plain", plain), ("stated", stated))}
    assert err["stated"] < 0.2 and err["stated"] < 0.7 * err["plain"]  # seed 0: 0.28 → 0.13, seed 5: 0.41 → 0.075
    assert "accel_offset_drift_x" in stated.parameters and "accel_offset_drift_x" not in plain.parameters
    v = stated.metadata["velocity_residuals"]
    assert np.isnan(v[0]).all() and np.nanmax(np.abs(v[1:])) < 0.06  # m/s, the equations' 0.02 m/s std
    # the path's velocity at the stated stops is near zero
    at = np.searchsorted(rec.t, stops.t[1])
    assert np.abs(stated.velocity[at, :2]).max() < 0.06


def test_a_method_without_fix_velocities_says_so(tmp_path):
    _, rec, fixes = _trolley(tmp_path, 0)
    velocity = np.full((len(fixes), 3), np.nan)
    velocity[1] = 0.0
    sol = interpolate(rec, replace(fixes, velocity=velocity), "straight-line")
    assert any("1 fixes state a velocity; straight-line does not use fix velocities" in n for n in sol.notes)
