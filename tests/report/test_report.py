"""The HTML report, the `navinterp report` command and the PNG figures, checked against the truth."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from navinterp.cli import main
from navinterp.export import write_solution
from navinterp.model import Reference
from navinterp.report import write_report
from navinterp.report.example import simulated
from navinterp.report.figures import write_figures
from navinterp.report.stats import error_statistics, euler_degrees, reference_errors


@pytest.fixture(scope="module")
def example():
    return simulated("free-path", seed=1, duration=20.0, fix_every_s=4.0)


def _arr(v):
    """A plotly trace array: a list, or base64 typed data {"dtype", "bdata"}."""
    if isinstance(v, dict):
        import base64

        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=np.dtype(v["dtype"]))
    return np.asarray(v)


def _specs(text):
    js = text[text.index("var specs = ") + len("var specs = "):text.index(";\n  var config")]
    return {s["id"]: s["fig"] for s in json.loads(js.replace("<\\/", "</"))}


def test_report_is_self_contained_with_stable_ids(tmp_path, example):
    p = write_report(example.solution, tmp_path / "r.html", recording=example.recording, reference=example.reference)
    text = p.read_text(encoding="utf-8")
    import plotly.offline

    js = plotly.offline.get_plotlyjs()
    assert text.count(js) == 1  # plotly.js is embedded, once
    page = text.replace(js, "")
    assert "<script src=" not in page and "http" not in page.replace("https://plotly.com/", "")
    assert "Plotly.newPlot" in page
    specs = _specs(text)
    assert list(specs) == ["plan-view", "position-time", "velocity-time", "attitude-time", "residuals",
                           "magnetic-disturbance", "error-time", "sensor-data"]
    for pid in specs:
        assert f'<div id="{pid}" class="plot"></div>' in text
    names = [tr.get("name") for tr in specs["plan-view"]["data"]]
    assert names[-1] == "fixes" and "path (extrapolated)" in names and "reference trajectory" in names
    assert 'id="parameters"' in text and 'id="error-stats"' in text


def test_parameter_table_lists_every_parameter(tmp_path, example):
    text = write_report(example.solution, tmp_path / "r.html").read_text(encoding="utf-8")
    table = text[text.index('<table id="parameters">'):]
    table = table[:table.index("</table>")]
    rows = re.findall(r"<tr><td>(.*?)</td><td>(.*?)</td><td>(.*?)</td><td>(.*?)</td><td>(.*?)</td>", table)
    assert len(rows) == len(example.solution.parameters)
    for name, value, sigma, unit, source in rows:
        p = example.solution.parameters[name]
        assert float(value) == pytest.approx(p.value, rel=1e-5, abs=1e-12)
        assert float(sigma) == pytest.approx(p.sigma, rel=1e-2)
        assert unit == p.unit.replace("^", "^")
        assert source.startswith(p.source)


def test_error_statistics_equal_independent_values(example):
    sol, ref = example.solution, example.reference
    e = reference_errors(sol, ref)
    st = error_statistics(e, sol)
    # the path and the truth share the sample times: the error is the plain difference
    d = np.linalg.norm(sol.position - ref.position, axis=1)
    assert st["all"]["n"] == len(sol.t)
    assert st["all"]["rms"] == pytest.approx(np.sqrt(np.mean(d**2)), rel=1e-12)
    assert st["all"]["median"] == pytest.approx(np.median(d), rel=1e-12)
    assert st["all"]["max"] == pytest.approx(d.max(), rel=1e-12)
    ext = sol.t > sol.fixes.t[-1]
    assert st["extrapolated"]["max"] == pytest.approx(d[ext].max(), rel=1e-12)
    assert st["interpolated"]["n"] + st["extrapolated"]["n"] == len(sol.t)


def test_withheld_points_are_listed_with_their_error(tmp_path, example):
    sol, cp = example.solution, example.checkpoints
    text = write_report(sol, tmp_path / "r.html", reference=cp).read_text(encoding="utf-8")
    table = text[text.index('<table id="reference-points">'):]
    table = table[:table.index("</table>")]
    rows = re.findall(r"<tr><td>([^<]*)</td>(?:<td>[^<]*</td>){3}<td>([^<]*)</td>", table)
    assert len(rows) == len(cp)
    truth = np.linalg.norm(sol.position_at(cp.t) - cp.position, axis=1)
    np.testing.assert_allclose([float(r[1]) for r in rows], truth, rtol=1e-3)
    plan = _specs(text)["plan-view"]
    pts = next(tr for tr in plan["data"] if tr.get("name") == "withheld reference points")
    np.testing.assert_array_equal(_arr(pts["x"]), cp.position[:, 0])


def test_euler_degrees_of_known_rotations():
    from scipy.spatial.transform import Rotation

    want = np.array([[10.0, -20.0, 30.0], [0.0, 0.0, -170.0], [-45.0, 5.0, 90.0]])  # roll, pitch, yaw
    q = Rotation.from_euler("ZYX", want[:, ::-1], degrees=True).as_quat()[:, [3, 0, 1, 2]]
    np.testing.assert_allclose(euler_degrees(q), want, atol=1e-9)


def test_report_without_attitude_velocity_or_flags(tmp_path, example):
    sol = replace(example.solution, attitude=None, velocity=None, metadata={})
    text = write_report(sol, tmp_path / "r.html").read_text(encoding="utf-8")
    specs = _specs(text)
    assert "attitude-time" not in specs and "magnetic-disturbance" not in specs and "error-time" not in specs
    assert "This method has no attitude" in text


def test_report_command_reads_the_solution_files(tmp_path, example):
    d = tmp_path / "sol"
    write_solution(example.solution, d)
    ref = tmp_path / "truth.csv"
    r = example.reference
    np.savetxt(ref, np.column_stack([r.t, r.position]), delimiter=",", header="t[s],x[m],y[m],z[m]", comments="",
               fmt="%.17g")
    res = CliRunner().invoke(main, ["report", str(d), "--reference", str(ref), "--figures"])
    assert res.exit_code == 0, res.output
    text = (d / "report.html").read_text(encoding="utf-8")
    specs = _specs(text)
    assert "error-time" in specs and "magnetic-disturbance" in specs
    path = next(tr for tr in specs["plan-view"]["data"] if tr.get("name") == "path (between fixes)")
    inside = ~example.solution.extrapolated
    np.testing.assert_array_equal(_arr(path["x"]), example.solution.position[inside, 0].astype(np.float32))
    assert (d / "plan.png").stat().st_size > 10_000 and (d / "error.png").exists()


def test_figures(tmp_path, example):
    pytest.importorskip("matplotlib")
    paths = write_figures(example.solution, tmp_path, reference=example.reference)
    assert [p.name for p in paths] == ["plan.png", "error.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in write_figures(example.solution, tmp_path / "n")] == ["plan.png"]


def test_reference_in_another_frame_is_refused(example):
    from navinterp.errors import NavinterpError

    r = Reference(example.reference.t, example.reference.position, frame_name="NED")
    with pytest.raises(NavinterpError, match="frame"):
        reference_errors(example.solution, r)


def test_long_paths_are_drawn_decimated_with_full_statistics(tmp_path):
    """A path of 10^5+ samples is drawn at every k-th sample (the file stays small enough to open);
    the summary says so and the error statistics still use every sample."""
    from navinterp.estimate import Solution
    from navinterp.model import Fixes
    from navinterp.report.html import MAX_DISPLAY_POINTS, display_indices, write_report

    n = 200_000
    t = np.arange(n) * 0.01
    pos = np.column_stack([np.sin(t / 100), np.cos(t / 100), np.zeros(n)])
    fixes = Fixes(t=t[[0, n // 2, n - 1]], position=pos[[0, n // 2, n - 1]])
    sol = Solution(method="test", t=t, position=pos + 0.01, position_sigma=np.full((n, 3), 0.1), fixes=fixes,
                   residuals=np.zeros((3, 3)))
    ref = Reference(t=t, position=pos)
    out = write_report(sol, tmp_path / "r.html", reference=ref)
    html = out.read_text()
    k = int(np.ceil(n / MAX_DISPLAY_POINTS))
    assert f"plots drawn at every {k}th sample" in html
    assert len(display_indices(n)) == n // k + 1
    assert out.stat().st_size < 15e6  # undecimated: about 80 MB
    # statistics from all 200 000 samples: the error is 0.01 m on each axis everywhere, |e| = 0.01732 m
    assert re.search(r"<td>all</td><td>200000</td><td>0\.01732", html)


def test_report_states_the_coverage_of_sigma_against_the_truth(tmp_path, example):
    text = write_report(example.solution, tmp_path / "r.html", reference=example.reference).read_text(encoding="utf-8")
    table = text[text.index('<table id="sigma-coverage">'):]
    table = table[:table.index("</table>")]
    cells = re.findall(r"<td>(.*?)</td>", table)
    # by hand: the path and σ at the truth's times, |error| ≤ k σ over every axis value with both
    sol, ref = example.solution, example.reference
    err = np.column_stack([np.interp(ref.t, sol.t, sol.position[:, a]) for a in range(3)]) - ref.position
    sig = np.column_stack([np.interp(ref.t, sol.t, sol.position_sigma[:, a]) for a in range(3)])
    ok = np.isfinite(err) & np.isfinite(sig)
    for k, cell in zip((1, 2, 3), cells[:3], strict=True):
        assert float(cell.rstrip("%")) == pytest.approx(100 * np.mean(np.abs(err[ok]) <= k * sig[ok]), abs=0.06)
    nees = dict(part.split() for part in cells[3].split(", "))
    for a, axis in enumerate("xyz"):
        if ok[:, a].any():
            assert float(nees[axis]) == pytest.approx(np.mean((err[ok[:, a], a] / sig[ok[:, a], a]) ** 2), rel=2e-3)
