"""The `smoother` method (navigation filter + RTS smoother) against simulated truth with known
sensor errors and against the real rtklib drive (RTK reference), without a magnetometer."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from simulated import max_horizontal_error_at

import navinterp
from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.model import Recording

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_accuracy import simulate


@pytest.fixture(scope="module")
def drive(datasets):
    folder = datasets / "rtklib-gnss-imu" / "drive_0708"
    rec = navinterp.read(folder / "imu_1934.csv").recording
    fixes = navinterp.read_fixes(folder / "gnss_1934_sf.pos", recording=rec)
    return rec, fixes.select((fixes.t >= rec.t[0]) & (fixes.t <= rec.t[-1]))


def test_drive_outage_bridged_without_magnetometer(drive):
    """30 s of RTK epochs removed (180–210 s, with a stop): the smoothed path stays within a metre
    of the removed epochs (straight lines: tens of metres), the forward filter within 15 m; the
    IMU-to-fix clock offset is found (the drive's logging delay, about 0.1–0.3 s)."""
    rec, fixes = drive
    assert "magnetometer" not in rec
    gone = (fixes.t > 180.0) & (fixes.t < 210.0)
    sol = interpolate(rec, fixes.select(~gone), "smoother")
    at = fixes.t[gone] - sol.metadata["time_offset_s"]
    smoothed = max_horizontal_error_at(sol, at, fixes.position[gone, :2])
    forward = max_horizontal_error_at(sol, at, fixes.position[gone, :2], "forward_position")
    line = interpolate(rec, fixes.select(~gone), "straight-line")
    straight = max_horizontal_error_at(line, fixes.t[gone], fixes.position[gone, :2])
    assert smoothed < 1.0, smoothed  # measured 0.25 m
    assert forward < 15.0, forward  # measured 10 m
    assert straight > 10 * smoothed
    assert -0.4 < sol.metadata["time_offset_s"] < -0.1
    assert any("non-holonomic" in n for n in sol.notes)
    assert not any("pedestrian" in n for n in sol.notes)  # a vehicle: no walker's constraint
    # the fixes are consistent with the filter's σ where it has them
    assert 0.3 < sol.metadata["nis_per_row"] < 3.0


def test_drive_outlier_fix_rejected_and_named(drive):
    rec, fixes = drive
    keep = fixes.select(np.ones(len(fixes), bool))
    k = int(np.searchsorted(keep.t, 300.0))
    keep.position[k, 0] += 30.0
    sol = interpolate(rec, keep, "smoother")
    assert not sol.metadata["fix_accepted"][k]
    assert any(f"t = {keep.t[k]:.3f} s" in n and "rejected" in n for n in sol.notes)
    # the path ignores it: the true position (the fix without its 30 m) is close by
    at = keep.t[k] - sol.metadata["time_offset_s"]
    true = keep.position[k, :2] - [30.0, 0.0]
    assert max_horizontal_error_at(sol, np.array([at]), true[None]) < 0.5


def test_thesis_walk_mems_three_fixes():
    """The thesis walk with a MEMS IMU (biases 0.1–0.2 m/s², 0.3–0.5 °/s, scale and misalignment
    errors, quantisation): three fixes and the rests give the path to a few centimetres. The
    biases are found; with the gyro misalignment estimated (auto for the consumer grade) the
    accelerometer's y bias trades with it over this short walk (σ 0.056 m/s² against 0.0056 without
    the states; its error 0.057 m/s² on this seed, 0.003 without), and the σ says so."""
    res, rec, fixes = simulate("thesis-walk-mems", seed=3)
    sol = interpolate(rec, fixes, "smoother")
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    assert err.max() < 0.1, err.max()  # measured 0.014–0.025 m over seeds 0–2
    # the accelerometer and gyro biases are found (the simulated constant parts, body frame)
    # the constant part seen at 1 g: bias plus the z scale error times gravity (level board)
    model = res.scenario.accelerometer
    acc = np.array(model.bias) + np.array([0.0, 0.0, model.scale_error[2] * 9.80665])
    gyr = np.array(res.scenario.gyroscope.bias)
    est_a = np.array([sol.parameters[f"accel_bias_{a}"].value for a in "xyz"])
    sig_a = np.array([sol.parameters[f"accel_bias_{a}"].sigma for a in "xyz"])
    est_g = np.array([sol.parameters[f"gyro_bias_{a}"].value for a in "xyz"])
    assert np.all(np.abs(est_a - acc) < 3 * sig_a), (est_a, acc, sig_a)
    assert np.all(np.abs(est_g - gyr) < 5e-4), (est_g, gyr)
    fixed = interpolate(rec, fixes, "smoother", misalignment=False)
    est_a = np.array([fixed.parameters[f"accel_bias_{a}"].value for a in "xyz"])
    assert np.all(np.abs(est_a - acc) < 0.015), (est_a, acc)  # measured within 0.009 m/s²
    # σ covers the truth (simulated errors within the model's reach), the forward filter's too; the
    # normalised squared error per axis stays below 1 (the consumer grade's noise exceeds this IMU's)
    z = np.abs(sol.position - res.truth.p)[:, :2] / sol.position_sigma[:, :2]
    zf = np.abs(sol.metadata["forward_position"] - res.truth.p)[:, :2] / sol.metadata["forward_position_sigma"][:, :2]
    assert np.mean(z < 3.0) > 0.95 and np.mean(zf < 3.0) > 0.95
    assert np.all(np.mean(z**2, axis=0) < 1.0) and np.all(np.mean(zf**2, axis=0) < 1.0)


def test_foot_preset_start_and_end_fixes():
    """Foot-mounted MEMS at 200 Hz, two laps of a 10 × 5 m rectangle, fixes only at the start and
    the end (the same spot): zero-velocity updates in the stances carry the path; with the start
    heading given, the error stays below 1 % of the distance walked."""
    res, rec, fixes = simulate("foot", seed=2)
    sol = interpolate(rec, fixes, "smoother", heading_deg=0.0)
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    distance = np.sum(np.linalg.norm(np.diff(res.truth.p[:, :2], axis=0), axis=1))
    assert err.max() < 0.01 * distance, (err.max(), distance)  # measured 0.54 m of 72.6 m
    assert any("SHOE" in n for n in sol.notes)
    assert sol.metadata["zero_velocity_updates"] > 300
    # without the heading: the magnetometer's, said so
    sol = interpolate(rec, fixes, "smoother")
    assert any("from the magnetometer" in n for n in sol.notes)


def test_one_fix_is_dead_reckoning_with_growing_sigma():
    res, rec, fixes = simulate("thesis-walk-mems", seed=0)
    one = fixes.select(np.array([True] + [False] * (len(fixes) - 1)))
    sol = interpolate(rec, one, "smoother")
    sig = np.hypot(sol.position_sigma[:, 0], sol.position_sigma[:, 1])
    at = np.searchsorted(sol.t, [5.0, 16.0, 30.0])
    assert sig[0] < sig[at[0]] < sig[at[1]] < sig[at[2]]  # the σ of dead reckoning grows with time
    assert sig[-1] > 10 * sig[0]
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    assert np.mean(err < 3 * sig) > 0.9  # and says how far off the path may be
    assert np.all(np.isfinite(sol.position[:, :2]))


def test_without_magnetometer_auto_runs_and_considers_the_smoother(drive):
    rec, fixes = drive
    part = rec.between(60.0, 150.0)
    every = fixes.select((fixes.t >= 60.0) & (fixes.t <= 150.0))
    every = every.select(np.arange(0, len(every), 40))
    sol = interpolate(part, every)
    assert "smoother" in sol.notes[0]
    assert np.all(np.isfinite(sol.position[:, :2]))


def test_bad_inputs_are_clear_errors():
    _, rec, fixes = simulate("thesis-walk-mems", seed=0)
    no_gyro = Recording(rec.t, {k: v for k, v in rec.channels.items() if k != "gyroscope"})
    with pytest.raises(NavinterpError, match="gyroscope"):
        interpolate(no_gyro, fixes, "smoother")
    with pytest.raises(NavinterpError, match="imu_grade"):
        interpolate(rec, fixes, "smoother", no_such_option=1)
    with pytest.raises(NavinterpError, match="unknown imu_grade"):
        interpolate(rec, fixes, "smoother", imu_grade="tactical")


@pytest.mark.parametrize("side, marker", [("left_sensor", "L_FCC"), ("right_sensor", "R_FCC")])
def test_gaitmap_foot_walk_with_start_turn_and_end_fixes(datasets, side, marker):
    """A real foot-mounted walk (gaitmap, 2 × 20 m out and back, 204.8 Hz, no magnetometer): the
    heel marker at the start, the turn and the end as fixes; the stances' zero-velocity updates
    carry the path to within 0.6 m of the marker over the whole walk (measured 0.29 / 0.37 m; the
    heading comes from the fixes' hypotheses; straight lines miss by 4 m)."""
    ds = navinterp.read(datasets / "gaitmap-example" / "imu_sample.csv", sensor=side)
    ref = ds.reference
    p = ref.metadata["markers"][marker]
    ok = np.flatnonzero(np.isfinite(p).all(axis=1))
    far = ok[np.argmax(np.linalg.norm(p[ok, :2] - p[ok[0], :2], axis=1))]
    idx = np.array([ok[0], far, ok[-1]])
    fixes = ref.as_fixes(idx, sigma=0.02)
    fixes.position[:] = p[idx]
    sol = interpolate(ds.recording, fixes, "smoother")
    est = np.column_stack([np.interp(ref.t, sol.t, sol.position[:, k]) for k in range(2)])
    err = np.linalg.norm(est - p[:, :2], axis=1)
    assert np.nanmax(err) < 0.6, np.nanmax(err)
    assert any("SHOE" in n for n in sol.notes) and any("most likely of 12" in n for n in sol.notes)


def test_gaitmap_start_and_end_only_sigma_holds_the_unknown_heading(datasets):
    """The gaitmap walk with its start and end fixes only (one spot, no magnetometer): nothing
    tells the heading, and the path may be turned by any angle about the first fix. Its σ must say
    so: the filter's own linearised yaw σ shrank to a few degrees (σ 2.2 m at the turn, 19 m out,
    where the path ran 38 m off), so σ (x, y) carries each sample's distance from the first fix
    (measured: the truth within 3σ on 100 % and 97 % of the samples, left and right)."""
    ds = navinterp.read(datasets / "gaitmap-example" / "imu_sample.csv", sensor="right_sensor")
    ref = ds.reference
    p = ref.metadata["markers"]["R_FCC"]
    ok = np.flatnonzero(np.isfinite(p).all(axis=1))
    idx = np.array([ok[0], ok[-1]])
    fixes = ref.as_fixes(idx, sigma=0.02)
    fixes.position[:] = p[idx]
    sol = interpolate(ds.recording, fixes, "smoother")
    assert any("heading is unobservable" in n for n in sol.notes)
    est = np.column_stack([np.interp(ref.t[ok], sol.t, sol.position[:, k]) for k in range(2)])
    sig = np.column_stack([np.interp(ref.t[ok], sol.t, sol.position_sigma[:, k]) for k in range(2)])
    z = np.abs(est - p[ok, :2]) / sig
    assert np.mean((z < 3.0).all(axis=1)) > 0.95
    r = np.linalg.norm(sol.position[:, :2] - p[ok[0], :2], axis=1)
    assert np.all(sol.position_sigma[:, :2] >= r[:, None] - 1e-9)
    fwd = sol.metadata["forward_position_sigma"]
    r_fwd = np.linalg.norm(sol.metadata["forward_position"][:, :2] - p[ok[0], :2], axis=1)
    assert np.all(fwd[:, :2] >= r_fwd[:, None] - 1e-9)


def test_heights_only_without_magnetometer_runs_with_the_heading_unobservable():
    """Fixes with heights only (no x, y) and no magnetometer: the heading is unobservable, the path
    turns about its start, and σ (x, y) says so (it took the first horizontal fix as the pivot and
    failed where there is none)."""
    from simulated import read_back

    from navinterp.model import Fixes

    _, rec, fixes = read_back("foot", 0)
    rec.channels.pop("magnetometer")
    position = np.full((2, 3), np.nan)
    position[:, 2] = 0.0
    heights = Fixes(t=fixes.t[[0, -1]], position=position, sigma=np.full((2, 3), 0.05))
    sol = interpolate(rec, heights, "smoother", history=False)
    assert any("heading is unobservable" in n for n in sol.notes)
    r = np.linalg.norm(sol.position[:, :2] - sol.position[0, :2], axis=1)
    assert np.all(sol.position_sigma[:, :2] >= r[:, None] - 1e-9)


def test_auto_by_rule_falls_back_when_dead_reckoning_failed():
    """The 2006 board on a trolley, two fixes at the same spot: the smoother (what the rule picks)
    dead-reckons hundreds of metres off and its σ says so; auto then takes straight lines, with a
    warning naming why (1042 m → 20 m measured)."""
    res, rec, fixes = simulate("trolley", seed=0)
    sol = interpolate(rec, fixes)
    assert sol.method == "straight-line"
    assert any("dead reckoning failed" in n for n in sol.notes)
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    assert err.max() < 25.0
    # where the dead reckoning holds (the foot preset's stances) the smoother stays
    res, rec, fixes = simulate("foot", seed=0)
    assert interpolate(rec, fixes).method == "smoother"


def test_drive_outage_sigma_grows_to_cover_the_removed_epochs(drive, monkeypatch):
    """The same 30 s removed: the forward innovations at the 4 Hz fixes show an error the filter's
    process noise leaves out, and σ grows inside the outage to hold the removed RTK epochs within
    3σ (the pooled NIS factor alone held 70 % of them: the filter was consistent at the 4 Hz fixes)
    with a NEES near 1, while σ along the fixes elsewhere stays the filter's own."""
    from navinterp.estimate import uncertainty

    rec, fixes = drive
    gone = (fixes.t > 180.0) & (fixes.t < 210.0)
    sol = interpolate(rec, fixes.select(~gone), "smoother")
    monkeypatch.setattr(uncertainty, "INNOVATION_FIT", False)
    plain = interpolate(rec, fixes.select(~gone), "smoother")
    at = fixes.t[gone] - sol.metadata["time_offset_s"]
    err = np.column_stack([np.interp(at, sol.t, sol.position[:, a]) for a in range(3)]) - fixes.position[gone]
    sig = np.column_stack([np.interp(at, sol.t, sol.position_sigma[:, a]) for a in range(3)])
    within = float(np.mean(np.abs(err) <= 3 * sig))
    assert within >= 0.95, within  # measured 98.9 %
    # and not far beyond: the growth is a velocity random walk (an acceleration walk fitted on the
    # 4 Hz fixes' sub-second gaps set σ here 2–3× the error, NEES 0.19 over the three axes)
    nees = float(np.mean((err / sig) ** 2))
    assert 0.5 <= nees <= 2.0, nees  # measured 1.23
    fit = sol.metadata["uncertainty"]["innovation_fit"]
    assert fit["x"]["c"] > 0 and fit["z"]["c"] > 0
    assert fit["x"]["term"] == 1 and fit["z"]["term"] == 1
    assert any("forward filter's innovations" in n for n in sol.notes)
    away = sol.t < 170.0  # dense fixes: the grown term vanishes there
    ratio = sol.position_sigma[away, :2] / plain.position_sigma[away, :2]
    assert np.median(ratio) < 1.2, np.median(ratio)
    np.testing.assert_array_equal(sol.position, plain.position)  # σ only: the path is the filter's


def test_start_and_end_fix_sigma_gets_the_grades_default_walk(monkeypatch):
    """A figure-eight with a start and an end fix only, under an error model the defaults were not
    set on (bench_coverage's randomised draw, seed 4; the defaults were calibrated on 1000–1002): no
    innovation to fit, so the consumer grade's default vertical velocity walk
    (`uncertainty.SMOOTHER_DEFAULT`) bridges the height's σ between the fixes. Without it the height
    was within 3σ on 58 % of the samples (NEES 8.0); with it 100 % (NEES 1.42). The path is the same."""
    from bench_coverage import simulate as simulate_randomised
    from navinterp.estimate import uncertainty
    from navinterp.estimate.uncertainty import coverage

    res, rec, fixes = simulate_randomised("figure-eight", 4, True)
    assert len(fixes) == 2
    opts = {"declination_deg": res.scenario.magnetometer.earth.declination_deg}
    sol = interpolate(rec, fixes, "smoother", history=False, **opts)
    assert sol.metadata["uncertainty"]["default_walk"] == {"z": [0.0, 0.0123, 0.0]}
    err = sol.position - res.truth.p
    c = coverage(err[:, 2:], sol.position_sigma[:, 2:])
    assert c["within_3"] >= 0.99 and 0.5 <= c["nees"][0] <= 2.0, c  # measured 100 %, NEES 1.42
    monkeypatch.setattr(uncertainty, "SMOOTHER_DEFAULT",
                        {g: (uncertainty.Unmodelled(), uncertainty.Unmodelled()) for g in uncertainty.SMOOTHER_DEFAULT})
    plain = interpolate(rec, fixes, "smoother", history=False, **opts)
    np.testing.assert_array_equal(sol.position, plain.position)
    np.testing.assert_array_equal(sol.position_sigma[:, :2], plain.position_sigma[:, :2])  # x, y: no default
    c0 = coverage(err[:, 2:], plain.position_sigma[:, 2:])
    assert c0["within_3"] < 0.7 and c0["nees"][0] > 4.0, c0  # the premise: 58 %, NEES 8.0 without


def test_sparse_fixes_sigma_scaled_by_the_errors_at_withheld_fixes(monkeypatch):
    """Nine fixes on a stair walk whose error model the defaults were not set on (bench_coverage's
    randomised draw, seed 1): the forward innovations at so few fixes cannot tell the drift between
    them from a factor, and x's σ was too small (NEES 2.87 over the walk, 96.4 % within 3σ). With
    sparse fixes the smoother's σ is tested at withheld fixes by default (leave-one-out, as
    `cross_validate` does), and scaled: NEES 1.05, 100 %. The path is the same."""
    from bench_coverage import simulate as simulate_randomised
    from navinterp.estimate import methods
    from navinterp.estimate.uncertainty import coverage
    from navinterp.model import Fixes

    res, rec, _ = simulate_randomised("stairs", 1, True)
    truth = res.truth
    idx = np.linspace(0, len(truth.t) - 1, 9).astype(int)
    noisy = truth.p[idx] + np.random.default_rng(1).normal(0.0, 0.05, (9, 3))
    fixes = Fixes(t=truth.t[idx], position=noisy, sigma=np.full((9, 3), 0.05))
    opts = {"declination_deg": res.scenario.magnetometer.earth.declination_deg}
    sol = interpolate(rec, fixes, "smoother", history=False, **opts)
    assert sol.metadata["loo_sigma"]["folds"] == 7 and sol.metadata["loo_sigma"]["scale"] > 1.0
    c = coverage((sol.position - truth.p)[:, :2], sol.position_sigma[:, :2])
    assert c["within_3"] >= 0.99 and c["nees"][0] <= 2.0, c  # measured 100 %, NEES x 1.05
    monkeypatch.setattr(methods, "SPARSE_LOO_METHODS", frozenset())
    plain = interpolate(rec, fixes, "smoother", history=False, **opts)
    assert "loo_sigma" not in plain.metadata
    np.testing.assert_array_equal(sol.position, plain.position)
    c0 = coverage((plain.position - truth.p)[:, :2], plain.position_sigma[:, :2])
    assert c0["nees"][0] > 2.0, c0  # the premise: without the test σ was too small (2.87)
