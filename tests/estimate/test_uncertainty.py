"""The σ of the methods on error models they do not contain, and the χ² test of the fixes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from simulated import fixes_every, read_back

from navinterp.estimate.methods import METHODS, interpolate
from navinterp.estimate.uncertainty import Unmodelled, coverage, unmodelled_variance
from navinterp.model import Fixes
from navinterp.sim import presets
from navinterp.sim.temperature import Ramp


def test_random_walk_pinned_at_fixes_is_the_brownian_bridge():
    # a position random walk of q² m²/s measured exactly at 0, 10 and 30 s: q²·(t−a)(b−t)/(b−a)
    # between fixes, q²·(t − 30) after the last
    q = 0.2
    t = np.linspace(0.0, 40.0, 401)
    var = unmodelled_variance(t, np.array([0.0, 10.0, 30.0]), np.full(3, 1e-6), Unmodelled(position_m_sqrt_s=q))
    a = np.where(t <= 10, 0.0, 10.0)
    b = np.where(t <= 10, 10.0, 30.0)
    bridge = q**2 * (t - a) * (b - t) / (b - a)
    inside = t <= 30
    np.testing.assert_allclose(var[inside], bridge[inside], atol=2e-4)
    np.testing.assert_allclose(var[~inside], q**2 * (t[~inside] - 30.0), rtol=0.02)


def test_acceleration_walk_grows_as_t_to_the_5_after_the_last_fix():
    q = Unmodelled(acceleration_m_s2_sqrt_s=0.01)
    t = np.array([0.0, 5.0, 10.0, 20.0])
    var = unmodelled_variance(t, np.array([0.0]), np.array([1e-6]), q)
    np.testing.assert_allclose(var[1:], 1e-4 * t[1:] ** 5 / 20, rtol=0.01)


def test_sigma_covers_the_truth_on_an_error_model_the_defaults_were_not_set_on():
    # the thesis walk with a tilt drifting 2.5° unseen by the gyro and the board warming by 6 °C (the
    # defaults were set on the benchmark's --calibrate draws, seeds 1000 and up): free-double's fit σ
    # alone holds the truth within 3σ on 78–93 % of the samples; with what the model leaves out
    # on ≥ 95 % at each seed
    sc = replace(presets.scenario("thesis-walk"), tilt_drift_deg=2.5, tilt_drift_azimuth_deg=60.0,
                 temperature=Ramp(26.5, 32.5, 0.0, 38.0))
    old, new = [], []
    for seed in range(3):
        res, rec, fixes = read_back(sc, seed)
        sol = interpolate(rec, fixes, "free-double", history=False)
        fit_only = METHODS["free-double"].fit(rec, fixes)
        e = sol.position - res.truth.p
        new.append(coverage(e, sol.position_sigma)["within_3"])
        old.append(coverage(e, fit_only.position_sigma)["within_3"])
        assert "σ includes what the model leaves out (thesis IMU" in " ".join(sol.notes)
    assert min(new) >= 0.95, new
    assert max(old) < 0.95 and np.mean(old) < 0.9, old


def _trolley(sigma_stated: float, noise: float, seed: int = 3) -> tuple:
    """The trolley-line preset with a fix every 4 s, each off the truth by `noise` m (std) and
    stating `sigma_stated`."""
    sc = presets.scenario("trolley-line")
    _, rec, _ = read_back(sc, seed)
    fixes, truth = fixes_every(sc, rec.t[-1], 4.0, sigma=sigma_stated)
    rng = np.random.default_rng(seed)
    fixes = replace(fixes, position=truth + noise * rng.standard_normal(truth.shape))
    return rec, fixes


def test_chi2_warning_names_the_worst_fix_when_the_sigma_is_wrong():
    rec, fixes = _trolley(sigma_stated=0.05, noise=0.02)
    pos = fixes.position.copy()
    pos[5, 0] += 0.6  # one fix 0.6 m off in x, stating 5 cm
    bad = Fixes(t=fixes.t, position=pos, sigma=fixes.sigma, frame_name=fixes.frame_name)
    sol = interpolate(rec, bad, "parallel-double", history=False)
    warnings = [n for n in sol.notes if "inconsistent with their σ" in n]
    assert len(warnings) == 1, sol.notes
    assert f"fix 5 at t = {fixes.t[5]:.6g} s, x residual" in warnings[0]
    assert sol.metadata["fix_consistency"]["worst"][:3] == [5, pytest.approx(fixes.t[5]), "x"]
    assert sol.metadata["fix_consistency"]["p"] < 1e-3


def test_chi2_warning_fires_when_every_sigma_is_too_small():
    rec, fixes = _trolley(sigma_stated=0.002, noise=0.05)  # 5 cm errors stated as 2 mm
    sol = interpolate(rec, fixes, "parallel-double", history=False)
    assert any("inconsistent with their σ" in n for n in sol.notes), sol.notes


def test_no_chi2_warning_on_consistent_fixes():
    rec, fixes = _trolley(sigma_stated=0.05, noise=0.05)
    sol = interpolate(rec, fixes, "parallel-double", history=False)
    assert not any("inconsistent with their σ" in n for n in sol.notes), sol.notes
    assert sol.metadata["fix_consistency"]["p"] >= 1e-3


def test_run_prints_the_chi2_warning_naming_the_worst_fix(tmp_path, capsys):
    from navinterp.cli import run
    from navinterp.export import write_fixes

    sc = presets.scenario("trolley-line")
    res = presets.run(sc, seed=3)
    presets.write(res, tmp_path)
    fixes, truth = fixes_every(sc, res.t[-1], 4.0)
    pos = truth + 0.02 * np.random.default_rng(3).standard_normal(truth.shape)
    pos[7, 1] -= 0.8  # fix 7 (28 s) 0.8 m off in y, stating 5 cm
    write_fixes(replace(fixes, position=pos), tmp_path / "bad.csv")
    assert run(["run", str(tmp_path / "board.log"), "--rate", str(sc.rate_hz), "--fixes", str(tmp_path / "bad.csv"),
                "--method", "parallel-double", "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if "inconsistent with their σ" in ln)
    assert line.startswith("note: warning:") and "worst: fix 7 at t = 28 s, y residual" in line


def test_smoother_sigma_scaled_by_root_nis_only_when_overconfident():
    from navinterp.estimate.uncertainty import account
    from navinterp.solution import Solution

    t = np.linspace(0.0, 10.0, 11)
    fixes = Fixes(t=np.array([0.0, 10.0]), position=np.zeros((2, 3)), sigma=np.full((2, 3), 0.05))
    rec = _recording(t)
    for nis, factor in ((4.0, 2.0), (0.3, 1.0)):
        sol = Solution("smoother", t, np.zeros((11, 3)), np.full((11, 3), 0.1), fixes, np.zeros((2, 3)),
                       metadata={"nis_per_row": nis})
        account(sol, rec, 0.05)
        np.testing.assert_allclose(sol.position_sigma[:, :2], 0.1 * factor)
        # z (a consumer recording, a start and an end fix: no innovation to fit) gets the grade's
        # default vertical velocity walk (0.0123 m/s/√s) too, added unscaled and bridged: next to
        # none at the fixes (the end: PIN·σ), the most near half-way (after it: the first fix holds the velocity too)
        added = sol.position_sigma[:, 2] ** 2 - (0.1 * factor) ** 2
        assert added[0] < 1e-9 and added[-1] <= (0.1 * 0.05) ** 2 + 1e-12 and np.argmax(added) in (5, 6), added
        assert 1e-3 < added[5] < 2e-3, added  # measured 1.38e-3 m² at 5 s, whatever the NIS
        assert any("NIS" in n for n in sol.notes) == (factor > 1)


def _recording(t):
    from navinterp.model import Channel, Recording

    accel = Channel("accelerometer", np.zeros((len(t), 3)), "m/s^2", axes=("x", "y", "z"))
    return Recording(t=t, channels={"accelerometer": accel}, metadata={"format": "imu-csv"})


def _velocity_walk_innovations(rng, fix_t, q):
    """Innovations at `fix_t` of a predictor that knows the path exactly at each fix and carries its
    velocity from the fixes before (the best linear prediction, position and velocity states) when
    the truth's position error is driven by a velocity random walk of q m/s/√s, drawn at 0.1 s."""
    fine = np.arange(fix_t[0], fix_t[-1] + 0.05, 0.1)
    v = np.cumsum(rng.normal(0.0, q * np.sqrt(0.1), len(fine)))
    p = np.concatenate([[0.0], np.cumsum(v[:-1] * 0.1)])
    truth = np.interp(fix_t, fine, p)
    x, P = np.zeros(2), np.zeros((2, 2))
    out = [0.0]
    x[0] = truth[0]
    for k in range(1, len(fix_t)):
        dt = fix_t[k] - fix_t[k - 1]
        F = np.array([[1.0, dt], [0.0, 1.0]])
        x, P = F @ x, F @ P @ F.T + q**2 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        out.append(truth[k] - x[0])
        gain = P[:, 0] / P[0, 0]
        x = x + gain * (truth[k] - x[0])
        P = P - np.outer(gain, P[0, :])
    return np.array(out)


def test_smoother_innovation_fit_finds_the_unmodelled_velocity_walk_and_the_overconfidence():
    # forward innovations at fixes 1 s apart and 5–40 s apart in turn, made of a velocity random walk the filter did not
    # model (0.02 m/s/√s) and the filter's own predicted error with its variance ×2.5: the fit names
    # the walk and finds both sizes
    from navinterp.estimate.uncertainty import innovation_fit

    rng = np.random.default_rng(7)
    gaps = np.where(np.arange(300) % 2, 1.0, rng.uniform(5.0, 40.0, 300))
    fix_t = np.concatenate([[0.0], np.cumsum(gaps)])
    t = np.arange(0.0, fix_t[-1] + 0.05, 0.1)
    fwd, fix_sigma, q, k_true = 0.3, 0.05, 0.02, 2.5
    inn = np.full((len(fix_t), 3), np.nan)
    for a in (0, 1):
        inn[:, a] = _velocity_walk_innovations(rng, fix_t, q) + rng.normal(
            0.0, np.sqrt(k_true * (fwd**2 + fix_sigma**2)), len(fix_t))
    position = np.zeros((len(fix_t), 3))
    position[:, 2] = np.nan
    fixes = Fixes(t=fix_t, position=position, sigma=np.full((len(fix_t), 3), fix_sigma))
    meta = {"forward_position_sigma": np.full((len(t), 3), fwd), "fix_innovation": inn,
            "fix_accepted": np.ones(len(fix_t), bool), "epoch_t": t}
    fit = innovation_fit(t, fixes, meta, 0.05)
    assert fit is not None and set(fit) == {0, 1}
    assert fit[0]["term"] == 1  # the velocity random walk, not the position's or the acceleration's
    assert fit[0]["c"] == pytest.approx(q**2, rel=0.3)
    assert fit[0]["k"] == pytest.approx(k_true, rel=0.35)


def test_z_takes_the_vertical_densities_and_x_y_the_horizontal():
    """free-strapdown on a consumer IMU: x and y get the horizontal walks (a drifting tilt leaks
    gravity there), z its own (none: the calibration's z covered every preset without any); a method
    with no vertical entry (fit-tracks, whose z is a line between the fixes' heights) keeps its
    horizontal densities on z."""
    from navinterp.estimate.uncertainty import UNMODELLED, model_sigma

    t = np.linspace(0.0, 60.0, 601)
    ft = np.array([0.0, 30.0, 60.0])
    fixes = Fixes(ft, np.zeros((3, 3)), np.full((3, 3), 0.05))
    fit = np.full((len(t), 3), 0.01)
    sig, info = model_sigma("free-strapdown", "consumer", t, fit, fixes, {}, 0.05)
    q = UNMODELLED["consumer"]["free-strapdown"]
    expect = np.sqrt(fit[:, 0] ** 2 + unmodelled_variance(t, ft, np.full(3, 0.05), q))
    np.testing.assert_allclose(sig[:, 0], expect)
    np.testing.assert_allclose(sig[:, 1], expect)
    np.testing.assert_allclose(sig[:, 2], 0.01)  # the fit's σ alone
    assert sig[150, 0] > 0.5  # midway between fixes 30 s apart: 0.054 m/s/√s over 15 s
    assert info["vertical"] == [0.0, 0.0, 0.0]
    line, _ = model_sigma("fit-tracks", "thesis", t, fit, fixes, {}, 0.05)
    np.testing.assert_allclose(line[:, 2], line[:, 0])


def test_double_integration_sigma_holds_its_misfit_at_the_fixes():
    """free-double's σ with its residuals at the fixes: the excess r² − σ_fix² added at each fix and
    carried linearly between fixes (midway: a quarter of each end's), nothing where r ≤ σ_fix; and
    on a simulated walk the samples within 1 s of a fix are covered (the walk and fixes of
    test_loo_sigma: a 3° tilt drift, a fix every 4 s, 5 cm noise)."""
    from navinterp.estimate import uncertainty as u

    t = np.linspace(0.0, 20.0, 201)
    fixes = Fixes(t=[0.0, 10.0, 20.0], position=np.zeros((3, 3)), sigma=np.full((3, 3), 0.05))
    res = np.array([[2.0, 0.01, np.nan], [0.0, 0.01, np.nan], [1.0, 0.01, np.nan]])
    sig = np.full((len(t), 3), 0.1)
    meta = {"chi2": 1.0, "dof": 5}
    plain, _ = u.model_sigma("free-double", "consumer", t, sig, fixes, meta, 0.05)
    held, _ = u.model_sigma("free-double", "consumer", t, sig, fixes, {**meta, "fix_residuals": res}, 0.05)
    added = held**2 - plain**2
    np.testing.assert_allclose(added[[0, 100, 200], 0], [4.0 - 0.0025, 0.0, 1.0 - 0.0025], atol=1e-12)
    np.testing.assert_allclose(added[50, 0], (4.0 - 0.0025) / 4, atol=1e-12)
    np.testing.assert_allclose(added[:, 1:], 0.0, atol=1e-12)  # y within the fixes' σ; z no residual

    from test_loo_sigma import _walk

    res_, rec, fx = _walk("thesis-walk", 0, 4.0, tilt_drift_deg=3.0, tilt_drift_azimuth_deg=60.0)
    sol = interpolate(rec, fx, "free-double", history=False)
    near = np.min(np.abs(sol.t[:, None] - fx.t[None, :]), axis=1) < 1.0
    c = coverage((sol.position - res_.truth.p)[near, :2], sol.position_sigma[near, :2])
    assert c["within_3"] >= 0.99, c
