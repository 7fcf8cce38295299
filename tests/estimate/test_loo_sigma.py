"""σ scaled by the errors at withheld fixes (navinterp.estimate.loo_sigma): where the model leaves
out more than its σ holds, and not where the model holds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from simulated import fixes_every, read_back

from navinterp.estimate.loo_sigma import Fold, check
from navinterp.estimate.methods import interpolate
from navinterp.estimate.uncertainty import coverage
from navinterp.model import Fixes, Recording
from navinterp.sim import presets


def _walk(preset: str, seed: int, every_s: float, **errors) -> tuple:
    """The preset (with `errors` added to its scenario) read back from its log, and fixes every
    `every_s` s off the truth by 5 cm (std), stating 5 cm."""
    sc = replace(presets.scenario(preset), **errors)
    res, rec, _ = read_back(sc, seed)
    fixes, truth = fixes_every(sc, rec.t[-1], every_s, sigma=0.05)
    fixes = replace(fixes, position=truth + 0.05 * np.random.default_rng(seed).standard_normal(truth.shape))
    return res, rec, fixes


def test_scale_is_the_factor_the_errors_exceed_sigma_by():
    # 400 folds whose errors are drawn with twice the σ they state, the fix σ negligible: σ² ×4
    rng = np.random.default_rng(1)
    kept = Fixes(t=np.array([0.0, 10.0]), position=np.zeros((2, 3)), sigma=np.full((2, 3), 1e-3))
    folds = [Fold(np.array([5.0]), 2.0 * 0.3 * rng.standard_normal((1, 2)), np.full((1, 3), 0.3),
                  np.full((1, 2), 1e-3), "straight-line", kept, {}) for _ in range(400)]
    r = check(folds, "consumer", 1e-3)
    assert r is not None and r.dof == 800 and r.p < 1e-6
    assert r.scale == pytest.approx(np.mean([np.mean(f.error**2) for f in folds]) / 0.09, rel=1e-3)
    assert 3.5 < r.scale < 4.5
    # the same errors at the σ they were drawn with: no scaling
    same = [replace(f, sigma=np.full((1, 3), 0.6)) for f in folds]
    assert check(same, "consumer", 1e-3).scale == 1.0  # type: ignore[union-attr]
    # two folds 10σ off fail the test, but are too few to scale σ by
    two = [replace(f, error=np.array([[3.0, -3.0]])) for f in folds[:2]]
    r2 = check(two, "consumer", 1e-3)
    assert r2 is not None and r2.p < 1e-6 and r2.scale == 1.0


def test_withheld_errors_inflate_sigma_where_the_model_leaves_out_a_tilt_drift(monkeypatch):
    # the thesis walk with a 3° tilt drift unseen by the gyro and a fix every 4 s: free-double's
    # model σ (with the unmodelled terms and χ²/dof) holds the truth within 3σ on 87–89 % of the
    # samples at these seeds; scaled by the leave-one-out errors, on all of them. (Its misfit at the
    # fixes, `uncertainty.MISFIT_AT_FIXES`, covers this walk by itself: left out here, so that the
    # test is of the leave-one-out scaling.)
    from navinterp.estimate import uncertainty

    monkeypatch.setattr(uncertainty, "MISFIT_AT_FIXES", ())
    for seed in (0, 2):
        res, rec, fixes = _walk("thesis-walk", seed, 4.0, tilt_drift_deg=3.0, tilt_drift_azimuth_deg=60.0)
        plain = interpolate(rec, fixes, "free-double", history=False)
        tested = interpolate(rec, fixes, "free-double", history=False, cross_validate=True)
        e = (plain.position - res.truth.p)[:, :2]
        before, after = coverage(e, plain.position_sigma[:, :2]), coverage(e, tested.position_sigma[:, :2])
        assert before["within_3"] < 0.92, before
        assert after["within_3"] >= 0.99, after
        assert all(v < 1.0 for v in after["nees"]), after  # type: ignore[union-attr]
        loo = tested.metadata["loo_sigma"]
        assert loo["p"] < 0.05 and loo["scale"] > 2.0 and loo["folds"] == len(fixes) - 2
        np.testing.assert_allclose(tested.position_sigma[:, :2], plain.position_sigma[:, :2] * np.sqrt(loo["scale"]))
        np.testing.assert_array_equal(tested.position_sigma[:, 2], plain.position_sigma[:, 2])
        warning = next(n for n in tested.notes if "withheld fixes exceed the σ" in n)
        assert warning.startswith("warning:") and f"worst: t = {loo['worst'][0]:.6g} s" in warning


def test_no_inflation_where_the_model_holds():
    # the trolley line as simulated, a fix every 4 s: parallel-double's σ covers the truth there,
    # the withheld errors agree with it and σ stays as the model gives it
    res, rec, fixes = _walk("trolley-line", 3, 4.0)
    plain = interpolate(rec, fixes, "parallel-double", history=False)
    tested = interpolate(rec, fixes, "parallel-double", history=False, cross_validate=True)
    loo = tested.metadata["loo_sigma"]
    assert loo["scale"] == 1.0 and loo["p"] >= 0.05 and loo["dof"] == 2 * (len(fixes) - 2)
    np.testing.assert_array_equal(tested.position_sigma, plain.position_sigma)
    assert any(n.startswith("σ agrees with the errors at") for n in tested.notes)
    assert coverage((plain.position - res.truth.p)[:, :2], plain.position_sigma[:, :2])["within_3"] >= 0.95


def test_auto_tests_its_choice_at_the_withheld_fixes():
    # auto's cross-validation folds feed the test: the trolley line's accelerometer alone (the
    # candidates: parallel-double and straight lines), a fix every 4 s
    _, rec, fixes = _walk("trolley-line", 3, 4.0)
    accel = Recording(t=rec.t, channels={"accelerometer": rec["accelerometer"]}, metadata=rec.metadata)
    sol = interpolate(accel, fixes, history=False)
    assert "leave-one-out" in sol.notes[0]
    loo = sol.metadata["loo_sigma"]
    assert loo["folds"] == len(fixes) - 2 and loo["dof"] == 2 * loo["folds"]


def test_named_method_without_a_fix_to_withhold_says_so():
    _, rec, fixes = _walk("trolley-line", 3, 1e3)  # the start and the end fix only
    sol = interpolate(rec, fixes, "straight-line", history=False, cross_validate=True)
    assert "loo_sigma" not in sol.metadata
    assert "σ not cross-validated: no interior fix with x and y to withhold" in sol.notes


def test_run_cross_validate_prints_the_warning_and_writes_the_scaled_sigma(tmp_path, capsys):
    import csv

    from navinterp.cli import run
    from navinterp.export import write_fixes

    sc = replace(presets.scenario("thesis-walk"), tilt_drift_deg=3.0, tilt_drift_azimuth_deg=60.0)
    res = presets.run(sc, seed=0)
    presets.write(res, tmp_path)
    fixes, truth = fixes_every(sc, res.t[-1], 4.0, sigma=0.05)
    write_fixes(replace(fixes, position=truth + 0.05 * np.random.default_rng(0).standard_normal(truth.shape)),
                tmp_path / "fixes4.csv")
    args = ["run", str(tmp_path / "board.log"), "--rate", str(sc.rate_hz), "--fixes", str(tmp_path / "fixes4.csv"),
            "--method", "free-double"]
    assert run([*args, "-o", str(tmp_path / "plain")]) == 0
    assert "withheld" not in capsys.readouterr().out
    assert run([*args, "--cross-validate", "-o", str(tmp_path / "tested")]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "withheld fixes exceed" in ln)
    assert line.startswith("note: warning: the errors at 9 withheld fixes") and "σ of x and y scaled by" in line
    factor = float(line.split("σ of x and y scaled by ")[1].split()[0])

    def sigma_x(folder):
        with open(tmp_path / folder / "path.csv", newline="") as f:
            rows = csv.DictReader(line for line in f if not line.startswith("#"))
            return np.array([float(r["sigma_x[m]"]) for r in rows])

    # the printed factor has 3 significant digits: up to 0.5 % off the one applied
    np.testing.assert_allclose(sigma_x("tested"), factor * sigma_x("plain"), rtol=5e-3)


def test_free_strapdown_sigma_is_tested_at_withheld_fixes_where_they_are_sparse(monkeypatch):
    """free-strapdown meets its fixes, so the misfit at them cannot show a drift between them: on the
    randomised swinging walker of seed 1 (11 fixes 30 s apart) its σ held the truth within 3σ on
    61 % of the samples (NEES x, y 13.4, 10.6). Tested at withheld fixes by default (9 folds), σ is
    scaled by √10.1 and holds 100 % (NEES 1.33, 1.05); the path is the same."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    from bench_coverage import simulate as simulate_randomised
    from navinterp.estimate import methods

    res, rec, fixes = simulate_randomised("walker-a-swinging", 1, True)
    sol = interpolate(rec, fixes, "free-strapdown", history=False)
    assert sol.metadata["loo_sigma"]["folds"] == 9 and sol.metadata["loo_sigma"]["scale"] > 4.0
    c = coverage((sol.position - res.truth.p)[:, :2], sol.position_sigma[:, :2])
    assert c["within_3"] >= 0.99 and np.all(np.asarray(c["nees"]) <= 2.0), c
    monkeypatch.setattr(methods, "SPARSE_LOO_METHODS", frozenset())
    plain = interpolate(rec, fixes, "free-strapdown", history=False)
    assert "loo_sigma" not in plain.metadata
    np.testing.assert_array_equal(sol.position, plain.position)
    c0 = coverage((plain.position - res.truth.p)[:, :2], plain.position_sigma[:, :2])
    assert c0["within_3"] < 0.8 and np.all(np.asarray(c0["nees"]) > 5.0), c0  # the premise: σ was too small
