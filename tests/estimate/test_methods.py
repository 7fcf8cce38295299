"""Method registry, `auto`, and the main job `navinterp run` on the bundled example."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from simulated import read_back

import navinterp
from navinterp.cli import run
from navinterp.estimate.methods import METHODS, interpolate

EXAMPLE = Path(__file__).resolve().parents[2] / "examples/ms-indoor-walk/site1_F1_5dd9efa7c5b77e0006b17367.txt"


@pytest.fixture(scope="module")
def walk():
    ds = navinterp.read(EXAMPLE)
    fixes = ds.fixes.select(ds.fixes.t >= ds.recording.t[0])  # the first waypoint precedes the data
    return ds.recording, fixes


def test_every_method_states_unknowns_and_minimum():
    for m in METHODS.values():
        assert m.unknowns and m.minimum_fixes and m.description


def test_auto_cross_validates_and_beats_straight_lines_at_withheld_waypoints(walk):
    rec, fixes = walk
    use, withheld = fixes.select(slice(0, None, 2)), fixes.select(slice(1, None, 2))
    sol = interpolate(rec, use, "auto")
    assert sol.notes[0].startswith(f"method auto chose {sol.method}: leave-one-out over ")
    err = np.linalg.norm(sol.position_at(withheld.t)[:, :2] - withheld.position[:, :2], axis=1)
    line = interpolate(rec, use, "straight-line")
    err_line = np.linalg.norm(line.position_at(withheld.t)[:, :2] - withheld.position[:, :2], axis=1)
    # measured: auto 0.40 m (pdr, gyro heading), straight lines 2.57 m (median, withheld)
    assert np.median(err) < 0.5
    assert np.median(err) < 0.25 * np.median(err_line)


def test_unknown_method_is_named(walk):
    rec, fixes = walk
    with pytest.raises(navinterp.NavinterpError, match="unknown method 'magic'; methods are auto, parallel-double"):
        interpolate(rec, fixes, "magic")


def test_run_writes_the_path_and_the_report(tmp_path, capsys):
    out = tmp_path / "out"
    assert run(["run", str(EXAMPLE), "-o", str(out), "--report"]) == 0
    text = capsys.readouterr().out
    assert ("1 of 13 fixes lie outside the recording (0 .. 59.569 s) by more than 40 ms and are not used: -0.113 s"
            in text)
    assert "method auto chose" in text
    header = next(ln for ln in (out / "path.csv").read_text().splitlines() if not ln.startswith("#"))
    assert header.startswith("t[s],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],sigma_x[m],sigma_y[m],sigma_z[m]")
    path = navinterp.export.read_path(out / "path.csv")
    assert len(path.t) == 3000
    cal = json.loads((out / "calibration.json").read_text())
    assert cal["method"] == text.split("method: ")[1].split("\n")[0]
    assert (out / "report.html").stat().st_size > 1e6
    # explicit method and fixes file, through the generic fixes CSV
    fx = tmp_path / "fixes.csv"
    ds = navinterp.read(EXAMPLE)
    navinterp.export.write_fixes(ds.fixes.select(ds.fixes.t >= 0), fx)
    assert run(["run", str(EXAMPLE), "--fixes", str(fx), "--method", "straight-line", "-o", str(out)]) == 0
    assert "method: straight-line" in capsys.readouterr().out


def test_run_refuses_too_few_fixes_naming_them(tmp_path, capsys):
    fx = tmp_path / "fixes.csv"
    fx.write_text("t[s],x[m],y[m],z[m],sigma[m]\n0.5,0,0,0,0.1\n30,1,1,0,0.1\n")
    assert run(["run", str(EXAMPLE), "--fixes", str(fx), "--method", "parallel-double", "-o",
                str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    # the phone walk does not start at rest: start velocity unknown too, so 4 times are needed
    # told before fitting, from the method's requirements
    assert err.count("\n") == 1
    assert ("parallel-double needs fixes at 4 or more distinct times on x, y, z (2 given: 0.5 s, 30 s) — 4, not 3, "
            "as the recording does not start at rest" in err)


def test_run_on_a_simulated_board_log_with_origin_and_sensor_errors_over_time(tmp_path, capsys):
    from navinterp.sim import presets

    sc = presets.scenario("thesis-walk")
    presets.write(presets.run(sc, seed=1), tmp_path / "sim")
    out = tmp_path / "out"
    args = ["run", str(tmp_path / "sim/board.log"), "--rate", repr(sc.rate_hz), "--fixes",
            str(tmp_path / "sim/fixes.csv"), "--origin", "47.3769,8.5417,408", "-o", str(out), "--report"]
    assert run(args) == 0
    text = capsys.readouterr().out
    assert "method auto chose free-strapdown" in text  # 3 fixes: too few to cross-validate; the board turns
    from navinterp.export.geo import read_geojson

    lat_lon = read_geojson(out / "path.geojson")[0]  # lat, lon, h
    assert abs(lat_lon[0, 0] - 47.3769) < 1e-4 and abs(lat_lon[0, 1] - 8.5417) < 1e-4
    html = (out / "report.html").read_text()
    assert 'id="sensor-errors"' in html  # the ongoing calibration after each fix
    assert run([*args[:-3], "--origin", "47.3", "-o", str(out)]) == 2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_thesis_walk_with_the_thesis_board_within_a_metre(seed):
    """The thesis's own test (DIGEST ch. 6): 10 m along x and back in 38 s, fixes at the start,
    at 16 s and at the end, the 2006 board's sensors simulated with their errors, the attitude
    estimated (not the truth). The thesis's path peaked at 30 m; the target is 1 m."""
    res, rec, fixes = read_back("thesis-walk", seed)
    sol = interpolate(rec, fixes, "auto")
    assert sol.method == "free-strapdown"
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    assert err.max() < 0.5  # free-strapdown: 0.19 m median (benchmarks/bench_accuracy.py); free-double 0.40
    assert np.nanmax(np.abs(sol.residuals)) < 0.1


@pytest.mark.parametrize("seed", [0, 1])
def test_thesis_walk_with_a_modern_mems_imu_within_30_cm(seed):
    """The same walk with a modern MEMS IMU at 100 Hz (read back from its generic CSV): 0.3 m."""
    res, rec, fixes = read_back("thesis-walk-mems", seed)
    sol = interpolate(rec, fixes, "auto")
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    assert err.max() < 0.15  # free-strapdown: 0.06 m median (benchmarks/bench_accuracy.py); free-double 0.27


def test_auto_leaves_a_costly_candidate_out_of_long_cross_validations(walk, monkeypatch):
    """free-strapdown costs ~10 µs per sample and fit: beyond samples × folds of
    MAX_CV_SAMPLE_FOLDS it sits out the leave-one-out, and the reason says so."""
    from navinterp.estimate import methods

    rec, fixes = walk
    use = fixes.select(slice(0, None, 2))
    monkeypatch.setitem(methods.MAX_CV_SAMPLE_FOLDS, "free-strapdown", 1000.0)  # this walk: 3000 samples
    sol = interpolate(rec, use, "auto")
    reason = sol.notes[0]
    assert "free-strapdown sat out (3000 samples × " in reason and "--method free-strapdown" in reason
    assert "free-strapdown " not in reason.split("beyond the fixes' spacing): ")[1].split(";")[0]
    assert sol.method != "free-strapdown"


def test_auto_by_rule_never_picks_a_method_that_cannot_run():
    """A board that does not turn, with fixes at two times: the rule's model is parallel-double,
    which needs 3; auto says so and takes the next method that runs (issue 13: `_rule` now checks
    the requirements)."""
    from navinterp import interpolate
    from navinterp.model import Channel, Fixes, Recording

    n = 300
    t = np.arange(n) / 100.0
    rng = np.random.default_rng(3)
    accel = np.column_stack([0.2 * np.sin(t), np.zeros(n), np.full(n, 9.81)]) + 0.01 * rng.standard_normal((n, 3))
    gyro = 0.001 * rng.standard_normal((n, 3))
    rec = Recording(t, {"accelerometer": Channel("accelerometer", accel, "m/s^2", ("x", "y", "z")),
                        "gyroscope": Channel("gyroscope", gyro, "rad/s", ("x", "y", "z"))})
    fixes = Fixes(np.array([0.0, 2.99]), np.array([[0.0, 0.0, 0.0], [0.4, 0.0, 0.0]]), np.full((2, 3), 0.05))
    sol = interpolate(rec, fixes)
    assert sol.method in ("smoother", "straight-line")
    assert "but parallel-double needs fixes at 3 or more distinct times" in sol.notes[0], sol.notes[0]
    assert np.isfinite(sol.position[:, :2]).all()


def test_typed_options_reach_the_method_as_keywords_do():
    """`options=` takes a method's options dataclass (issue 13): the same solution as the keywords;
    a dataclass of another method is an error naming the method and its options; two values for one
    field are an error."""
    from navinterp import NavinterpError, interpolate
    from navinterp.estimate.double_integration import Options
    from navinterp.estimate.methods import METHODS
    from navinterp.estimate.navigation_filter import SmootherOptions

    _, rec, fixes = read_back("thesis-walk-mems", 2)
    typed = interpolate(rec, fixes, "smoother", options=SmootherOptions(imu_grade="industrial"))
    keywords = interpolate(rec, fixes, "smoother", imu_grade="industrial")
    default = METHODS["smoother"].solve(rec, fixes)
    np.testing.assert_array_equal(typed.position, keywords.position)
    assert np.abs(typed.position - default.position).max() > 1e-4  # the grade changed the solution
    assert METHODS["smoother"].options_type == (SmootherOptions,)
    with pytest.raises(NavinterpError, match=r"smoother takes no option .*its options are"):
        interpolate(rec, fixes, "smoother", options=Options())
    with pytest.raises(NavinterpError, match="'imu_grade' given twice"):
        interpolate(rec, fixes, "smoother", options=[SmootherOptions(), {"imu_grade": "thesis"}])
    with pytest.raises(NavinterpError, match="options must be a dict"):
        interpolate(rec, fixes, "smoother", options=3)
