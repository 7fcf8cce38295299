"""Round trips of the Solution exports, and their content checked against the solution."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from navinterp.errors import NavinterpError
from navinterp.export import (
    read_calibration,
    read_path,
    read_solution,
    write_calibration,
    write_geojson,
    write_gpx,
    write_path,
    write_solution,
)
from navinterp.export.calibration import calibration_dict
from navinterp.export.geo import read_geojson, read_gpx
from navinterp.model import LocalFrame
from navinterp.report.example import simulated


@pytest.fixture(scope="module")
def example():
    return simulated("free-path", seed=1, duration=20.0, fix_every_s=4.0)


def _same(a, b):
    assert a.dtype == np.float64 and b.dtype == np.float64
    assert a.shape == b.shape
    # bit-identical, NaN where NaN
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_path_round_trip_is_float64_exact(tmp_path, example, suffix):
    sol = example.solution
    p = write_path(sol, tmp_path / f"path{suffix}")
    back = read_path(p)
    _same(back.t, sol.t)
    _same(back.position, sol.position)
    _same(back.velocity, sol.velocity)
    _same(back.position_sigma, sol.position_sigma)
    _same(back.attitude, sol.attitude)
    assert np.array_equal(back.extrapolated, sol.extrapolated)
    assert back.extrapolated.sum() == np.sum(sol.t > sol.fixes.t[-1]) > 0
    assert np.array_equal(back.magnetic_disturbance, sol.metadata["magnetic_disturbance"])
    assert back.metadata["method"] == "free-double"
    assert back.metadata["frame"] == "ENU"


def test_path_csv_header_has_units_and_frame(tmp_path, example):
    p = write_path(example.solution, tmp_path / "path.csv")
    lines = p.read_text().splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    assert "# method: free-double" in comments
    assert "# frame: ENU" in comments
    assert any(ln.startswith("# units: t s; x, y, z m; vx, vy, vz m/s") for ln in comments)
    header = lines[len(comments)]
    assert header == ("t[s],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],sigma_x[m],sigma_y[m],sigma_z[m],"
                      "qw[1],qx[1],qy[1],qz[1],extrapolated,magnetic_disturbance")
    assert len(lines) - len(comments) - 1 == len(example.solution.t)
    first = lines[len(comments) + 1].split(",")
    assert float(first[1]) == example.solution.position[0, 0]


def test_path_without_attitude_or_velocity_has_empty_columns(tmp_path, example):
    n = len(example.solution.t)
    pos = example.solution.position.copy()
    pos[:, 2] = np.nan
    sol = replace(example.solution, attitude=None, velocity=None, position=pos, metadata={})
    p = write_path(sol, tmp_path / "path.csv")
    header = next(ln for ln in p.read_text().splitlines() if not ln.startswith("#"))
    assert "qw[1]" not in header and "magnetic_disturbance" not in header
    back = read_path(p)
    assert back.attitude is None and back.velocity is None and back.magnetic_disturbance is None
    assert np.isnan(back.position[:, 2]).sum() == n
    _same(back.position, pos)


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_calibration_round_trip(tmp_path, example, suffix):
    sol = example.solution
    p = write_calibration(sol, tmp_path / f"calibration{suffix}")
    back = read_calibration(p)
    want = calibration_dict(sol)
    assert back == want
    assert back["parameters"]["scale_x"]["value"] == sol.parameters["scale_x"].value
    assert back["parameters"]["scale_x"]["sigma"] == sol.parameters["scale_x"].sigma
    assert back["parameters"]["scale_z"]["source"] == sol.parameters["scale_z"].source == "prior"
    assert np.array_equal(np.array(back["covariance"]), sol.covariance)
    assert back["parameters"]["offset_x"]["unit"] == "m/s^2"


def test_calibration_json_is_strict_json_with_nonfinite(tmp_path, example):
    params = dict(example.solution.parameters)
    params["scale_x"] = replace(params["scale_x"], sigma=float("nan"), prior_sigma=float("inf"))
    sol = replace(example.solution, parameters=params)
    p = write_calibration(sol, tmp_path / "c.json")
    raw = json.loads(p.read_text(), parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert raw["parameters"]["scale_x"]["sigma"] == "NaN"
    back = read_calibration(p)
    assert np.isnan(back["parameters"]["scale_x"]["sigma"])
    assert back["parameters"]["scale_x"]["prior_sigma"] == np.inf


def test_write_solution_and_read_back(tmp_path, example):
    sol = example.solution
    paths = write_solution(sol, tmp_path / "out", parquet=True)
    names = sorted(p.name for p in paths)
    assert names == ["calibration.json", "calibration.toml", "path.csv", "path.geojson", "path.gpx", "path.parquet",
                     "residuals.csv"]
    back = read_solution(tmp_path / "out")
    assert back.method == sol.method and back.frame_name == sol.frame_name
    for name in ("t", "position", "position_sigma", "velocity", "attitude", "residuals", "covariance"):
        _same(getattr(back, name), np.asarray(getattr(sol, name)))
    _same(back.fixes.t, sol.fixes.t)
    _same(back.fixes.position, sol.fixes.position)
    _same(back.fixes.sigma, sol.fixes.sigma)
    assert back.fixes.geodetic_origin == sol.fixes.geodetic_origin
    assert back.parameters == sol.parameters
    assert back.parameter_names == sol.parameter_names
    assert back.notes == sol.notes
    assert back.metadata["chi2"] == sol.metadata["chi2"]
    assert np.array_equal(back.metadata["magnetic_disturbance"], sol.metadata["magnetic_disturbance"])
    assert back.residual_rms() == sol.residual_rms()


def test_residuals_file_matches_path_at_fixes(tmp_path, example):
    sol = example.solution
    write_solution(sol, tmp_path)
    lines = [ln for ln in (tmp_path / "residuals.csv").read_text().splitlines() if not ln.startswith("#")]
    header = lines[0].split(",")
    rows = np.array([[float(v) if v else np.nan for v in ln.split(",")] for ln in lines[1:]])
    assert len(rows) == len(sol.fixes)
    col = {h: rows[:, j] for j, h in enumerate(header)}
    # the residual is fix - path, and the path columns are the solution at the fix times
    for j, a in enumerate("xyz"):
        np.testing.assert_allclose(col[f"path_{a}[m]"], np.interp(sol.fixes.t, sol.t, sol.position[:, j]))
        np.testing.assert_array_equal(col[f"residual_{a}[m]"], sol.residuals[:, j])
        np.testing.assert_allclose(col[f"normalized_{a}[1]"], sol.residuals[:, j] / 0.05)


def test_no_geo_files_without_origin(tmp_path, example):
    sol = example.solution
    local = replace(sol, fixes=replace(sol.fixes, geodetic_origin=None))
    names = {p.name for p in write_solution(local, tmp_path)}
    assert "path.geojson" not in names and "path.gpx" not in names
    with pytest.raises(NavinterpError, match="geodetic origin"):
        write_geojson(local, tmp_path / "x.geojson")
    # an origin the user gives
    names = {p.name for p in write_solution(local, tmp_path / "o", origin=LocalFrame(-33.9, 151.2, 20.0))}
    assert "path.geojson" in names


@pytest.mark.parametrize("fmt", ["geojson", "gpx"])
def test_geodetic_round_trip_within_a_millimetre(tmp_path, example, fmt):
    sol = example.solution
    o = sol.fixes.geodetic_origin
    if fmt == "geojson":
        line, pts = read_geojson(write_geojson(sol, tmp_path / "p.geojson"))
        doc = json.loads((tmp_path / "p.geojson").read_text())
        assert doc["features"][0]["geometry"]["type"] == "LineString"
        assert [f["geometry"]["type"] for f in doc["features"][1:]] == ["Point"] * len(sol.fixes)
    else:
        line, pts = read_gpx(write_gpx(sol, tmp_path / "p.gpx"))
    assert len(line) == len(sol.t) and len(pts) == len(sol.fixes)
    # well inside the expected area: ~0.01 degree of the origin
    assert np.all(np.abs(line[:, 0] - o.lat0) < 0.01)
    enu = o.to_enu(line[:, 0], line[:, 1], line[:, 2])
    assert np.abs(enu - sol.position).max() < 1e-3
    fenu = o.to_enu(pts[:, 0], pts[:, 1], pts[:, 2])
    assert np.abs(fenu - sol.fixes.position).max() < 1e-3


def test_gpx_times_from_epoch(tmp_path, example):
    from datetime import datetime, timezone

    p = write_gpx(example.solution, tmp_path / "p.gpx", epoch=datetime(2024, 5, 1, 12, 0, 0, tzinfo=timezone.utc))
    text = p.read_text()
    assert text.count("<time>") == len(example.solution.t) + len(example.solution.fixes)
    t_last = example.solution.t[-1]
    assert f"2024-05-01T12:00:{t_last:09.6f}Z" in text
