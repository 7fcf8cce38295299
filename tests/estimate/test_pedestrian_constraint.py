"""The pedestrian aiding of the `smoother` (a device carried by a walker): the motion constraint
(no velocity across the walker's direction of travel or normal to the ground) and the speed from
the steps with its step length calibrated online from the GNSS, on a simulated hand-held walk
(truth known) and on the real rtklib walk (RTK reference), GNSS epochs removed, no magnetometer."""

from __future__ import annotations

import numpy as np
import pytest
from simulated import max_horizontal_error, max_horizontal_error_at, read_back

import navinterp
from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.model import Fixes, Recording
from navinterp.sim import presets


@pytest.fixture(scope="module")
def hand_walk(tmp_path_factory):
    """walker-a-hand (1.8 steps/s of 0.70 m, the phone held in front, MEMS IMU at 100 Hz) without
    its magnetometer, and GNSS-like fixes of the truth at 4 Hz with 2 cm noise."""
    res = presets.run(presets.scenario("walker-a-hand"), seed=0)
    folder = tmp_path_factory.mktemp("walker")
    presets.write(res, folder)
    rec = navinterp.read(folder / "imu.csv").recording
    rec = Recording(rec.t, {k: v for k, v in rec.channels.items() if k != "magnetometer"}, rec.metadata)
    rng = np.random.default_rng(1)
    ft = np.arange(rec.t[0] + 0.5, rec.t[-1] - 0.5, 0.25)
    truth = np.column_stack([np.interp(ft, res.t, res.truth.p[:, i]) for i in range(3)])
    return rec, ft, truth, truth + rng.normal(0.0, 0.02, truth.shape)


def test_simulated_hand_held_walk_outage_forward(hand_walk):
    """30 s of fixes removed in three places: the forward (real-time) filter with the pedestrian
    aiding stays within 2 m of the truth at the removed epochs, without it it drifts 3.7–7.5 m."""
    rec, ft, truth, pos = hand_walk
    worst = {"auto": 0.0, "off": 0.0}
    for a in (40.0, 120.0, 240.0):
        gone = (ft > a) & (ft < a + 30.0)
        fixes = Fixes(ft[~gone], pos[~gone], np.full(((~gone).sum(), 3), 0.02))
        for mode in worst:
            sol = interpolate(rec, fixes, "smoother", pedestrian=mode)
            forward = max_horizontal_error_at(sol, ft[gone], truth[gone, :2], "forward_position")
            smoothed = max_horizontal_error_at(sol, ft[gone], truth[gone, :2])
            worst[mode] = max(worst[mode], forward)
            assert smoothed < 0.5, (a, mode, smoothed)  # measured 0.04–0.16 m either way
            if mode == "auto":
                assert any("pedestrian motion constraint" in n for n in sol.notes)
                assert any("step length calibrated online" in n and "0.70 m" in n for n in sol.notes), sol.notes
                assert sol.metadata["nonholonomic_updates"] > 0
    # measured: 1.12 m with the pedestrian aiding (0.50, 0.82, 1.12), 7.46 m without (7.46, 6.08, 3.68)
    assert worst["auto"] < 2.0, worst
    assert worst["off"] > 3.0, worst


def test_real_hand_held_walk_outage(datasets):
    """rtklib walk_0827 (receiver and IMU in the hand, tight turns, no magnetometer), the RTK epochs
    of 60–90 s after the first removed: forward 12.2 m without the pedestrian aiding, with it
    within 6 m; the smoothed path stays within 0.8 m."""
    folder = datasets / "rtklib-gnss-imu" / "walk_0827"
    rec = navinterp.read(folder / "imu_1730.csv").recording
    full = navinterp.read_fixes(folder / "gnss_1730_sf.pos", recording=rec)
    full = full.select((full.t >= rec.t[0]) & (full.t <= rec.t[-1]))
    gone = (full.t > full.t[0] + 60.0) & (full.t < full.t[0] + 90.0)
    sol = interpolate(rec, full.select(~gone), "smoother")
    at = full.t[gone] - sol.metadata["time_offset_s"]
    forward = max_horizontal_error_at(sol, at, full.position[gone, :2], "forward_position")
    smoothed = max_horizontal_error_at(sol, at, full.position[gone, :2])
    assert any("pedestrian motion constraint" in n for n in sol.notes), sol.notes
    assert forward < 6.0, forward  # measured 3.33 m (12.2 m with pedestrian="off")
    assert smoothed < 0.8, smoothed  # measured 0.62 m (0.55 m off)


def test_pedestrian_options_are_checked(hand_walk):
    rec, ft, _, pos = hand_walk
    fixes = Fixes(ft, pos, np.full((len(ft), 3), 0.02))
    with pytest.raises(NavinterpError, match="pedestrian must be auto, on or off"):
        interpolate(rec, fixes, "smoother", pedestrian="yes")
    with pytest.raises(NavinterpError, match="pedestrian_sigma_m_s must be finite and > 0"):
        interpolate(rec, fixes, "smoother", pedestrian_sigma_m_s=0.0)


def test_auto_drops_the_constraint_where_it_predicts_the_fixes_worse():
    """The thesis-board rectangle (a runner, 1 Hz GNSS of 2.5 m, an outage 40-70 s), seed 4: the
    walker's constraint passes the detection but breaks there (max error 29.6 m with it on, 6.1 m
    without); `auto` keeps it only where the fixes' forward log-likelihood improves. The
    magnetometer's rows are kept (`magnetometer="on"`): with "auto" the run with the constraint gates
    off so many fixes that the field's rows are dropped as fighting them (`MAGNETIC_FIGHT`), and that
    alone brings it to 8.1 m."""
    res, rec, fixes = read_back("rectangle", 4, "gnss.csv")
    declination = res.scenario.magnetometer.earth.declination_deg

    def max_error(pedestrian):
        sol = interpolate(rec, fixes, "smoother", pedestrian=pedestrian, declination_deg=declination,
                          magnetometer="on")
        return max_horizontal_error(sol, res), sol.notes

    on, _ = max_error("on")
    auto, notes = max_error("auto")
    assert on > 15.0  # the constraint hurts on this run ...
    assert auto < 8.0  # ... and auto does without it
    assert any("pedestrian motion constraint not applied: it predicts the fixes worse" in n for n in notes)
