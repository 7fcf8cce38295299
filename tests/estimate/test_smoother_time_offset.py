"""The smoother's clock-offset state (`time_offset_state`) on simulated truth: the car preset with
RTK-like fixes (5 Hz, 0.1 m) stamped a known offset late or early (a fix stamped t was taken at
IMU time t − offset), so that the truth of the offset and of the path is known."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.model import Fixes
from navinterp.sim import presets


@pytest.fixture(scope="module")
def car():
    """(truth, recording, fixes) of the car preset, seed 0, its GNSS at 5 Hz with 0.1 m noise (the
    tunnel outage 30–60 s kept)."""
    sc = presets.scenario("car")
    sc = dataclasses.replace(sc, gnss={"period": 0.2, "sigma": 0.1, "outages": [(30.0, 60.0)]})
    res = presets.run(sc, seed=0)
    rec, fixes = presets.read_back(res, "gnss.csv")
    return res, rec, fixes


def _shifted(fixes: Fixes, offset: float) -> Fixes:
    return Fixes(t=fixes.t + offset, position=fixes.position, sigma=fixes.sigma)


def _errors(sol, res) -> np.ndarray:
    """Horizontal error (m) per sample against the truth (both at IMU time)."""
    return np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)


@pytest.mark.parametrize("offset", [0.15, -0.1])
def test_state_recovers_a_known_offset(car, offset):
    """From 0 s (no search), the state finds the offset within 3σ and 10 ms (measured +142.3 ± 3.7
    and −95.7 ± 3.5 ms), and the path is far closer to the truth than with the offset left at 0
    (measured median 0.12 vs 2.1 m and 0.08 vs 1.4 m)."""
    res, rec, fixes = car
    shifted = _shifted(fixes, offset)
    fixed = interpolate(rec, shifted, "smoother", time_offset_s=0.0)
    state = interpolate(rec, shifted, "smoother", time_offset_s=0.0, time_offset_state=True)
    m = state.metadata
    est, sigma = m["time_offset_s"], m["time_offset_sigma_s"]
    assert abs(est - offset) < min(3.0 * sigma, 0.010), (est, sigma)
    assert 1e-3 < sigma < 0.02  # told by the fixes: far below the 0.1 s prior
    assert m["time_offset_start_s"] == 0.0
    # a random constant: the forward filter's estimate at the end is the smoothed one
    assert abs(m["time_offset_forward_s"] - est) < 1e-9 and abs(m["time_offset_forward_sigma_s"] - sigma) < 1e-9
    assert any("clock offset as an error state" in n for n in state.notes)
    e_fixed, e_state = _errors(fixed, res), _errors(state, res)
    assert np.median(e_state) < 0.2 * np.median(e_fixed), (np.median(e_state), np.median(e_fixed))
    assert np.percentile(e_state, 90) < 0.5 * np.percentile(e_fixed, 90)
    # the solution's fix times map to IMU time with the estimate: the residuals at the fixes are small
    assert np.nanmedian(np.abs(state.residuals[:, :2])) < 0.15


def test_search_then_state_beats_the_search_alone(car):
    """`auto` offset (the grid and bounded search) refined by the state: closer to the truth than the
    search alone (measured +143.4 ± 3.7 ms vs the search's +138.2 ms; median path error 0.08 vs
    0.15 m), the search's value the state's start."""
    res, rec, fixes = car
    shifted = _shifted(fixes, 0.15)
    search = interpolate(rec, shifted, "smoother")
    both = interpolate(rec, shifted, "smoother", time_offset_state=True)
    start = both.metadata["time_offset_start_s"]
    assert start == search.metadata["time_offset_s"] and abs(start - 0.15) < 0.05
    assert abs(both.metadata["time_offset_s"] - 0.15) < abs(start - 0.15)
    assert np.median(_errors(both, res)) < 0.8 * np.median(_errors(search, res))


def test_auto_runs_the_state_where_the_fixes_are_dense(car):
    _, rec, fixes = car
    dense = interpolate(rec, fixes, "smoother", time_offset_state="auto")
    assert "time_offset_sigma_s" in dense.metadata
    # no offset in the simulation: the estimate is near 0 within its σ
    assert abs(dense.metadata["time_offset_s"]) < 3.0 * dense.metadata["time_offset_sigma_s"] + 0.002
    sparse = fixes.select(np.arange(len(fixes)) % 25 == 0)  # one fix every 5 s: not dense
    sol = interpolate(rec, sparse, "smoother", time_offset_state="auto")
    assert "time_offset_sigma_s" not in sol.metadata
    assert any("not estimated as a state" in n for n in sol.notes)


def test_bad_time_offset_options_are_named(car):
    _, rec, fixes = car
    with pytest.raises(NavinterpError, match="time_offset_state"):
        interpolate(rec, fixes, "smoother", time_offset_state="yes")
    with pytest.raises(NavinterpError, match="time_offset_sigma_s"):
        interpolate(rec, fixes, "smoother", time_offset_state=True, time_offset_sigma_s=0.0)
    with pytest.raises(NavinterpError, match="time_offset_walk_s"):
        interpolate(rec, fixes, "smoother", time_offset_state=True, time_offset_walk_s=-1.0)
