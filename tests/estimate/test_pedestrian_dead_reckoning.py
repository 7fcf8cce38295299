"""Pedestrian dead reckoning for walkers: step activity as the speed, the gyro's heading, rotation
and scale solved per segment between fixes (rotate-scale), and `auto` choosing it on the real
ms-indoor walks (every other waypoint a fix, the median error at the withheld ones)."""

from __future__ import annotations

import numpy as np
import pytest
from ms_indoor import median_withheld, split
from simulated import fixes_every, max_horizontal_error

import navinterp
from navinterp.estimate.baselines import BaselineOptions, DeadReckoningLinear, RotateScale
from navinterp.estimate.heading_integration import step_activity
from navinterp.estimate.methods import interpolate
from navinterp.model import Channel, Recording
from navinterp.sim import presets

WALKS = ["site1_F1_5dd9ef979191710006b57086.txt", "site1_F1_5dd9efa7c5b77e0006b17367.txt"]


@pytest.fixture(scope="module")
def free_path():
    """The simulated free path (MEMS IMU, a phone magnet attached 20-25 s, standing at the start
    and the end), with reference fixes every 8 s."""
    sc = presets.scenario("free-path")
    res = presets.run(sc, seed=0)
    rec = Recording(res.t, {"accelerometer": Channel("accelerometer", res.accel, "m/s^2", ("x", "y", "z")),
                            "gyroscope": Channel("gyroscope", res.gyro, "rad/s", ("x", "y", "z")),
                            "magnetometer": Channel("magnetometer", res.mag, "uT", ("x", "y", "z"))})
    fixes, _ = fixes_every(sc, rec.t[-1], 8.0)
    return res, rec, fixes


def test_gyro_heading_and_step_speed_on_a_simulated_walk(free_path):
    """Measured max errors (m): gyro heading + step activity 0.18; the compass instead 1.08 (the
    magnet turns it by tens of degrees for 5 s); a constant speed instead 2.05 (it walks on while
    the walker stands)."""
    res, rec, fixes = free_path
    steps = step_activity(rec)
    pdr = RotateScale(BaselineOptions(heading_source="gyro")).fit(rec, fixes, speed=steps)
    assert max_horizontal_error(pdr, res, skip_nan=False) < 0.3
    assert "heading from the gyro" in pdr.notes[0]
    compass = RotateScale().fit(rec, fixes, speed=steps)
    assert max_horizontal_error(compass, res, skip_nan=False) > 0.8
    constant = RotateScale(BaselineOptions(heading_source="gyro", speed_m_s=1.0)).fit(rec, fixes)
    assert max_horizontal_error(constant, res, skip_nan=False) > 1.5
    # the path passes through the fixes
    assert np.nanmax(np.abs(pdr.residuals[:, :2])) < 1e-9


def test_relative_heading_and_speed_proxy_are_checked(free_path):
    _, rec, fixes = free_path
    with pytest.raises(navinterp.NavinterpError, match="needs an absolute heading"):
        DeadReckoningLinear(BaselineOptions(heading_source="gyro", speed_m_s=1.0)).fit(rec, fixes)
    with pytest.raises(navinterp.NavinterpError, match="heading_source must be one of"):
        RotateScale(BaselineOptions(heading_source="magic"))
    with pytest.raises(navinterp.NavinterpError, match="speed must be a finite"):
        RotateScale().fit(rec, fixes, speed=np.ones(3))



# measured median errors at the withheld waypoints (m), PDR / gundog at 1 m/s with the compass /
# auto (its choice) — 5dd9ef97: 0.62 / 1.19 / 0.63 (PDR), 0.56 / 1.45 / 0.57 (PDR);
# 5dd9efa7: 0.50 / 1.32 / 0.50 (PDR), 0.55 / 1.30 / 0.96 (parallel-heading, step activity, current;
# 0.64 with pdr since that candidate left walks, test_auto_on_a_walk_does_not_pick_a_current)
@pytest.mark.parametrize("name", WALKS)
@pytest.mark.parametrize("parity", [0, 1])
def test_ms_indoor_pedestrian_dead_reckoning_and_auto(datasets, name, parity):
    r, use, held = split(datasets, name, parity)
    pdr = RotateScale(BaselineOptions(heading_source="gyro")).fit(r, use, speed=step_activity(r))
    compass_constant = RotateScale(BaselineOptions(speed_m_s=1.0)).fit(r, use)
    assert median_withheld(pdr, held) < 0.8
    assert median_withheld(pdr, held) < median_withheld(compass_constant, held)
    sol = interpolate(r, use, "auto")
    assert median_withheld(sol, held) <= 1.2, sol.notes[0]


def test_auto_on_a_walk_does_not_pick_a_current(datasets):
    """A walker carries no current: with pdr a candidate, parallel-heading on step activity with a
    current is not one. On 5dd9efa7, the second split, it won the 4-fold cross-validation by chance
    (0.96 m median at the withheld waypoints); auto now picks pdr (0.64 m measured then; 0.43 m since
    the step length exponent and the continuous similarity, test_ms_indoor_auto_within_half_a_metre)."""
    r, use, held = split(datasets, WALKS[1], 1)
    sol = interpolate(r, use, "auto")
    assert sol.method.startswith("pdr"), sol.method
    assert median_withheld(sol, held) < 0.7


# measured auto median / p90 / worst at the withheld waypoints (m), before (main of 2026-12-24) → with
# the step length exponent calibrated per walker and the similarity continuous along the path:
# 5dd9ef97 split 0 0.54 / 0.73 / 0.81 → 0.43 / 0.80 / 0.89; split 1 0.29 / 1.12 / 1.43 → 0.36 / 1.01 / 1.43;
# 5dd9efa7 split 0 0.40 / 1.34 / 1.55 → 0.31 / 1.19 / 1.36; split 1 0.64 / 1.38 / 1.93 → 0.43 / 1.14 / 1.67
@pytest.mark.parametrize("name", WALKS)
@pytest.mark.parametrize("parity", [0, 1])
def test_ms_indoor_auto_within_half_a_metre(datasets, name, parity):
    """Issue 15's target: auto's median at the withheld waypoints ≤ 0.5 m on each walk and split."""
    r, use, held = split(datasets, name, parity)
    sol = interpolate(r, use, "auto")
    assert sol.method.startswith("pdr"), sol.method
    assert median_withheld(sol, held) <= 0.46
