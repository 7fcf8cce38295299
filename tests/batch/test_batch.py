"""`navinterp batch`: six simulated recordings (one malformed) run locally and on a Dask
LocalCluster give `run`'s outputs, the same numbers either way; the malformed one is reported with
`run`'s error line and the others finish; summary.csv and index.html are written; a re-run skips,
--force redoes; manifest mistakes name the file, line and field."""

from __future__ import annotations

import csv
import json
import os
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import navinterp
from navinterp.batch import as_rows, read_manifest
from navinterp.batch.manifest import assign_names
from navinterp.cli import run as cli_run
from navinterp.errors import NavinterpError

OK_NAMES = ["walk1-imu", "walk2-imu", "walk3-imu", "walk4-imu", "board"]


def _summary(folder: Path) -> list[dict[str, str]]:
    with open(folder / "summary.csv", encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def _path_numbers(folder: Path) -> np.ndarray:
    """path.csv's numbers (its # lines and header left out)."""
    lines = [ln for ln in (folder / "path.csv").read_text(encoding="utf-8").splitlines() if not ln.startswith("#")]
    return np.loadtxt(lines[1:], delimiter=",")


@pytest.fixture(scope="module")
def local_run(walks, tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "out"
    rc = cli_run(["batch", str(walks.manifest), "-o", str(out), "-j", "2"])
    return out, rc


def test_local_batch_writes_runs_outputs_and_reports_the_malformed_one(walks, local_run, tmp_path, capsys):
    out, rc = local_run
    assert rc == 1  # one recording failed
    rows = _summary(out)
    assert [r["name"] for r in rows] == ["walk1-imu", "walk2-imu", "broken-imu", "walk3-imu", "walk4-imu", "board"]
    status = {r["name"]: r["status"] for r in rows}
    assert status == {**dict.fromkeys(OK_NAMES, "ok"), "broken-imu": "failed"}
    # the failure's line is the one `navinterp run` prints for that recording
    capsys.readouterr()
    assert cli_run(["run", str(walks.root / "broken/imu.csv"), "--fixes", str(walks.root / "broken/fixes.csv"),
                    "-o", str(tmp_path / "single")]) == 2
    run_line = capsys.readouterr().err.strip().splitlines()[-1]
    assert run_line.startswith("navinterp: error: ") and "line 41" in run_line
    broken = next(r for r in rows if r["name"] == "broken-imu")
    assert broken["error"] == run_line and broken["method"] == "" and broken["residual_rms[m]"] == ""
    # each recording's output set is `run`'s: the same files, byte for byte
    for name, rec, fixes, extra in (("walk1-imu", "walk1/imu.csv", "walk1/fixes.csv", []),
                                    ("board", "board5/board.log", "board5/fixes.csv",
                                     ["--rate", repr(walks.board_rate_hz)])):
        single = tmp_path / f"run-{name}"
        assert cli_run(["run", str(walks.root / rec), "--fixes", str(walks.root / fixes), "-o", str(single),
                        "--report", *extra]) == 0
        got = sorted(p.name for p in (out / name).iterdir())
        assert got == sorted(p.name for p in single.iterdir())
        assert "report.html" in got and "manifest.json" in got
        for f in ("path.csv", "residuals.csv", "calibration.json", "manifest.json"):
            assert (out / name / f).read_bytes() == (single / f).read_bytes(), (name, f)


def test_summary_figures_are_the_solutions(walks, local_run):
    """method, fixes, residual rms, the cross-validation error and the duration, against the API."""
    out, _ = local_run
    rows = {r["name"]: r for r in _summary(out)}
    for name, rec, fixes, kw in (("walk2-imu", "walk2/imu.csv", "walk2/fixes.csv", {"fix_sigma_m": 0.05}),
                                 ("walk4-imu", "walk4/imu.csv", "walk4/fixes6.csv", {})):
        ds = navinterp.read(walks.root / rec)
        sol = navinterp.interpolate(ds.recording, navinterp.read_fixes(walks.root / fixes, recording=ds.recording),
                                    **kw)
        r = rows[name]
        assert r["method"] == sol.method
        assert int(r["fixes"]) == len(sol.fixes)
        assert float(r["residual_rms[m]"]) == pytest.approx(sol.residual_rms(), rel=1e-12)
        assert float(r["duration[s]"]) == pytest.approx(sol.t[-1] - sol.t[0], abs=1e-9)
        assert 0 < float(r["run_time[s]"]) < 600
    # walk4 has six fixes: auto cross-validated, and its winner's error is the one its note states
    note = next(n for n in json.loads((out / "walk4-imu" / "calibration.json").read_text(encoding="utf-8"))["notes"]
                if n.startswith("method auto chose"))
    assert "leave-one-out over 4 withheld fixes" in note
    chosen = rows["walk4-imu"]["method"]
    stated = float(note.split(f": {chosen} ", 1)[1].split(" m")[0])
    assert float(rows["walk4-imu"]["loo_error[m]"]) == pytest.approx(stated, rel=5e-3)
    assert rows["walk1-imu"]["loo_error[m]"] == ""  # three fixes: too few to cross-validate
    assert rows["walk3-imu"]["method"] == "free-strapdown"


def test_index_links_each_report_and_works_offline(local_run):
    out, _ = local_run
    page = (out / "index.html").read_text(encoding="utf-8")
    for name in OK_NAMES:
        assert f'<a href="{name}/report.html">{name}</a>' in page
        assert (out / name / "report.html").is_file()
    assert 'href="broken-imu/report.html"' not in page and "line 41" in page
    assert "<script src=" not in page and 'Plotly.newPlot("overview"' in page
    assert "6 recordings: 5 with a path, 1 failed" in page


def test_index_renders_in_chromium(local_run, tmp_path):
    """The overview figure draws (plotly sets data-rendered) with no render error, offline."""
    import re
    import shutil
    import subprocess

    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("NAVINTERP_REQUIRE_BROWSER") == "1":
            pytest.fail("chromium not found (apt-get install -y chromium)")
        pytest.skip("chromium not found (apt-get install -y chromium)")
    out, _ = local_run
    r = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                        "--no-first-run", "--virtual-time-budget=30000", f"--user-data-dir={tmp_path / 'profile'}",
                        "--dump-dom", (out / "index.html").as_uri()], capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    assert re.search(r'<body[^>]*data-rendered="1"', r.stdout), "plotly did not draw the overview"
    assert not re.search(r'<body[^>]*data-render-error=', r.stdout)
    assert r.stdout.count('class="scatterlayer') >= 1


def test_dask_local_cluster_gives_the_same_outputs(walks, local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    out_local, _ = local_run
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        table = navinterp.batch(walks.manifest, out, client=client, progress=False)
    assert list(table["status"]) == ["ok", "ok", "failed", "ok", "ok", "ok"]
    local = {r["name"]: r for r in _summary(out_local)}
    for r in _summary(out):
        assert r["error"] == local[r["name"]]["error"]
        assert r["method"] == local[r["name"]]["method"]
        if r["status"] == "ok":
            a, b = _path_numbers(out / r["name"]), _path_numbers(out_local / r["name"])
            assert a.shape == b.shape and a.shape[0] > 1000
            assert np.array_equal(a, b, equal_nan=True), r["name"]
    assert (out / "index.html").is_file()


def test_rerun_skips_complete_sets_force_redoes_and_a_changed_input_is_redone(walks, tmp_path):
    rows = [r for r in read_manifest(walks.manifest) if r.recording.parent.name in ("walk1", "walk2", "broken")]
    out = tmp_path / "out"
    first = navinterp.batch(rows, out, n_jobs=1, report=False, progress=False)
    assert list(first["status"]) == ["ok", "ok", "failed"]
    manifest = out / "walk1-imu" / "manifest.json"
    stamp = manifest.stat().st_mtime_ns
    again = navinterp.batch(rows, out, n_jobs=1, report=False, progress=False)
    assert list(again["status"]) == ["skipped", "skipped", "failed"]
    assert manifest.stat().st_mtime_ns == stamp
    # the skipped rows carry the figures of their sets
    for col in ("method", "fixes", "residual_rms[m]", "duration[s]"):
        assert list(again[col][:2]) == list(first[col][:2])
    # a report asked for now is missing from the sets: redone
    with_report = navinterp.batch(rows, out, n_jobs=1, progress=False)
    assert list(with_report["status"]) == ["ok", "ok", "failed"] and (out / "walk1-imu" / "report.html").is_file()
    stamp = manifest.stat().st_mtime_ns
    assert list(navinterp.batch(rows, out, n_jobs=2, progress=False)["status"]) == ["skipped", "skipped", "failed"]
    forced = navinterp.batch(rows, out, n_jobs=2, force=True, report=False, progress=False)
    assert list(forced["status"]) == ["ok", "ok", "failed"]
    assert manifest.stat().st_mtime_ns != stamp and not (out / "walk1-imu" / "report.html").exists()
    # a set whose file changed is no complete set: redone; the same input bytes elsewhere: the set
    # stands; an input whose bytes changed: redone
    (out / "walk2-imu" / "path.csv").write_text("cut short\n", encoding="utf-8")
    copy = tmp_path / "copy" / "imu.csv"
    copy.parent.mkdir()
    copy.write_bytes((walks.root / "walk1/imu.csv").read_bytes())
    named = [as_rows([{"recording": copy, "fixes": walks.root / "walk1/fixes.csv", "name": "walk1-imu"}])[0],
             replace(rows[1], name="walk2-imu")]
    third = navinterp.batch(named, out, n_jobs=1, report=False, progress=False)
    assert list(third["status"]) == ["skipped", "ok"]
    lines = copy.read_text(encoding="utf-8").splitlines(keepends=True)
    last = lines[100].rstrip("\n")
    lines[100] = last[:-1] + ("1" if last[-1] != "1" else "2") + "\n"  # one digit of one temperature
    copy.write_text("".join(lines), encoding="utf-8")
    fourth = navinterp.batch(named[:1], out, n_jobs=1, report=False, progress=False)
    assert list(fourth["status"]) == ["ok"], fourth["error"][0]


def test_a_method_asked_for_that_the_set_was_not_made_with_is_redone(walks, tmp_path):
    out = tmp_path / "out"
    row = {"recording": str(walks.root / "walk1/imu.csv"), "fixes": str(walks.root / "walk1/fixes.csv")}
    assert list(navinterp.batch([row], out, n_jobs=1, report=False, progress=False)["method"]) == ["free-strapdown"]
    redo = navinterp.batch([{**row, "method": "straight-line"}], out, n_jobs=1, report=False, progress=False)
    assert list(redo["status"]) == ["ok"] and list(redo["method"]) == ["straight-line"]


def test_cli_exit_status_glob_and_summary(walks, tmp_path, capsys):
    out = tmp_path / "g"
    pattern = str(walks.root / "walk[12]" / "imu.csv")
    assert cli_run(["batch", pattern, "--fixes", "{dir}/fixes.csv", "-o", str(out), "-j", "1", "--no-report"]) == 0
    text = capsys.readouterr().out
    assert "2 recordings: 2 run, 0 skipped (complete already), 0 failed" in text
    assert [r["name"] for r in _summary(out)] == ["walk1-imu", "walk2-imu"]
    assert not (out / "walk1-imu" / "report.html").exists()
    assert cli_run(["batch", str(walks.root / "nowhere" / "*.csv"), "-o", str(out)]) == 2
    assert "no file matches" in capsys.readouterr().err
    assert cli_run(["batch", pattern, "-o", str(out), "-j", "1", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "give one of them" in capsys.readouterr().err
    assert cli_run(["batch", "--help"]) == 0
    assert "0 when every recording has its outputs (run or skipped), 1 when any failed, 2 for an error in the " \
        "manifest" in " ".join(capsys.readouterr().out.split())


def _manifest(tmp_path: Path, walks, text: str, suffix: str = ".csv") -> Path:
    p = walks.root / f"m-{tmp_path.name}{suffix}"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(("text", "where", "field"), [
    ("recording,fixes,colour\nwalk1/imu.csv,walk1/fixes.csv,red\n", "line 1", "colour"),
    ("recording,fixes\nwalk1/imu.csv,walk1/fixes.csv\n\nwalk2/imu.csv,walk2/nofixes.csv\n", "line 4", "fixes"),
    ("recording,fixes\n# a comment\nwalk9/imu.csv,walk1/fixes.csv\n", "line 3", "recording"),
    ("recording,fixes,method\nwalk1/imu.csv,walk1/fixes.csv,best\n", "line 2", "method"),
    ("recording,fixes,options\nwalk1/imu.csv,walk1/fixes.csv,--fix-sigma -1\n", "line 2", "options"),
    ("recording,fixes,options\nwalk1/imu.csv,walk1/fixes.csv,--colour red\n", "line 2", "options"),
    ("recording,fixes,options\nwalk1/imu.csv,walk1/fixes.csv,-o elsewhere\n", "line 2", "options"),
    ("recording,fixes,options\nwalk1/imu.csv,walk1/fixes.csv,-oelsewhere\n", "line 2", "options"),
    ("recording,fixes,options\nwalk1/imu.csv,walk1/fixes.csv,\"--rate '74\"\n", "line 2", "options"),
    ("recording,fixes\n,walk1/fixes.csv\n", "line 2", "recording"),
    ("recording,fixes,name\nwalk1/imu.csv,,a\nwalk2/imu.csv,,A\n", "line 3", "name"),
    ("recording,fixes\nwalk1/imu.csv,walk1/fixes.csv,extra\n", "line 2", "3"),
])
def test_manifest_errors_name_file_line_and_field(walks, tmp_path, capsys, text, where, field):
    m = _manifest(tmp_path, walks, text)
    out = tmp_path / "out"
    assert cli_run(["batch", str(m), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"navinterp: error: {m}, {where}, field {field}: "), err
    assert not (out / "summary.csv").exists()  # nothing run


def test_toml_manifest_and_its_errors(walks, tmp_path, capsys):
    good = _manifest(tmp_path, walks, f"""
[[recordings]]
recording = "walk1/imu.csv"
fixes = "walk1/fixes.csv"
options = {{fix-sigma = 0.05}}

[[recordings]]
recording = "board5/board.log"
fixes = "board5/fixes.csv"
name = "tag 17"
options = {{rate = {walks.board_rate_hz!r}, skip-bad-lines = true}}
""", ".toml")
    rows = read_manifest(good)
    assert [r.recording for r in rows] == [walks.root / "walk1/imu.csv", walks.root / "board5/board.log"]
    assert rows[0].params["fix_sigma"] == 0.05 and rows[1].params["rate"] == walks.board_rate_hz
    assert rows[1].params["skip_bad_lines"] is True
    assert assign_names(rows) == ["imu", "tag_17"]
    bad = _manifest(tmp_path, walks, """
[[recordings]]
recording = "walk1/imu.csv"

[[recordings]]
recording = "walk2/imu.csv"
fixes = "walk2/missing.csv"
""", ".toml")
    assert cli_run(["batch", str(bad), "-o", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip().startswith(f"navinterp: error: {bad}, line 7, field fixes: ")
    with pytest.raises(NavinterpError, match=r"line 3, field colour: unknown key 'colour'"):
        read_manifest(_manifest(tmp_path, walks, '[[recordings]]\nrecording = "walk1/imu.csv"\ncolour = 1\n',
                                ".toml"))


def test_names_collide_by_the_stated_rule(walks):
    r = walks.root
    rows = as_rows([{"recording": r / "walk1/imu.csv"}, {"recording": r / "walk2/imu.csv"},
                    {"recording": r / "walk1/imu.csv"}, {"recording": r / "board5/board.log"},
                    {"recording": r / "walk3/imu.csv", "name": "board"}])
    assert assign_names(rows) == ["walk1-imu", "walk2-imu", "walk1-imu-2", "board5-board", "board"]
    with pytest.raises(NavinterpError, match="is a file batch writes"):
        assign_names(as_rows([{"recording": r / "walk1/imu.csv", "name": "index.html"}]))


def test_navinterp_batch_is_callable_either_way(walks, tmp_path):
    import importlib

    mod = importlib.import_module("navinterp.batch")
    assert navinterp.batch is mod and callable(navinterp.batch)
    table = navinterp.batch([{"recording": str(walks.root / "walk1/imu.csv"),
                              "fixes": str(walks.root / "walk1/fixes.csv")}], tmp_path / "o", n_jobs=1,
                            report=False, progress=False)
    assert list(table.columns) == ["name", "recording", "status", "method", "fixes", "residual_rms[m]",
                                   "loo_error[m]", "duration[s]", "run_time[s]", "error"]
    assert str(table["fixes"].dtype) == "Int64" and table["fixes"][0] == 3


def test_without_pandas_or_dask_the_errors_say_what_to_install(walks, tmp_path, monkeypatch):
    from navinterp.batch.runner import connect

    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"navinterp\[pandas\]"):
        navinterp.batch(walks.manifest, tmp_path / "o")
    assert not (tmp_path / "o").exists()  # checked before any work
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(NavinterpError, match=r"navinterp\[dask\]"):
        connect("tcp://127.0.0.1:1")


def _dies_on_walk2(task):
    """A worker's work that kills its process on one recording (as the OOM killer would)."""
    if task.name == "walk2-imu":
        os._exit(9)
    from navinterp.batch.job import run_task

    return run_task(task)


def test_a_worker_process_that_dies_fails_its_recordings_and_the_rest_are_reported(walks, tmp_path):
    from navinterp.batch.runner import _local, make_tasks

    rows = read_manifest(walks.manifest)[:2]
    tasks = make_tasks(rows, tmp_path / "o", report=False)
    got = dict(_local(tasks, 2, work=_dies_on_walk2))
    assert sorted(got) == [0, 1]
    assert got[1]["status"] == "failed" and "worker process ended abruptly" in got[1]["error"]
    assert got[1]["error"].startswith(f"navinterp: error: {tasks[1].recording}: ")
    # walk1 either finished before the pool broke or is reported the same way: never lost
    assert got[0]["status"] == "ok" or "ended abruptly" in got[0]["error"]
