"""Bad inputs through the command line (issue 14): each ends in one line `navinterp: error: ...`
naming the file or option, exit code 2, and no traceback; output sets are atomic and consistent,
identical runs give identical bytes, and an interrupted run never leaves a set `report` accepts."""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import navinterp
from navinterp.cli import run
from navinterp.estimate.methods import interpolate

EXAMPLE = Path(__file__).resolve().parents[1] / "examples/ms-indoor-walk/site1_F1_5dd9efa7c5b77e0006b17367.txt"
FAST = ["--method", "straight-line"]
FIXES = "t[s],x[m],y[m],z[m],sigma[m]\n1.0,0,0,0,0.1\n30,5,3,0,0.1\n58,1,1,0,0.1\n"
GEO_FIXES = "t[s],lat[deg],lon[deg],h[m],sigma[m]\n1.0,{lat},{lon},400,0.1\n30,47.0001,8.0001,400,0.1\n"
IMU_HEADER = "t[s],acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2],gyr_x[rad/s],gyr_y[rad/s],gyr_z[rad/s]\n"


def cli(args, capsys) -> tuple[int, str, str]:
    """Run the navinterp command in-process; an exception escaping it is the traceback the tests forbid."""
    try:
        code = run([str(a) for a in args])
    except BaseException as e:  # any escape is the failure under test
        pytest.fail(f"Traceback: {type(e).__name__}: {e} escaped `navinterp {' '.join(map(str, args))}`")
    out = capsys.readouterr()
    return code, out.out, out.err


def assert_one_line_error(code: int, err: str, *names: str) -> str:
    assert code == 2, err
    assert "Traceback" not in err
    line = err.strip()
    assert "\n" not in line, f"more than one line:\n{err}"
    assert line.startswith("navinterp: error: "), line
    for n in names:
        assert n in line, f"{n!r} not named in: {line}"
    return line


@pytest.fixture(scope="module")
def board_log(tmp_path_factory) -> tuple[Path, float]:
    """A simulated thesis board log and its sample rate."""
    from navinterp.sim import presets

    d = tmp_path_factory.mktemp("sim")
    sc = presets.scenario("thesis-walk")
    presets.write(presets.run(sc, seed=1), d)
    return d / "board.log", sc.rate_hz


def _imu_csv(tmp_path: Path, name: str, header: str = IMU_HEADER, row: str | None = None, n: int = 50) -> Path:
    rows = [row or f"{i / 100!r},0,0,9.81,0,0,0" for i in range(n)]
    p = tmp_path / name
    p.write_text(header + "\n".join(rows) + "\n", encoding="utf-8")
    return p


# ------------------------------------------------------------------ text encodings


def test_fixes_not_utf8(tmp_path, capsys):
    fx = tmp_path / "fixes.csv"
    fx.write_bytes(("# source: M\xfcnchen\n" + FIXES).encode("latin-1"))
    code, _, err = cli(["run", EXAMPLE, "--fixes", fx, *FAST, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, str(fx), "UTF-8")


def test_fixes_with_bom_are_read(tmp_path, capsys):
    fx = tmp_path / "fixes.csv"
    fx.write_bytes(b"\xef\xbb\xbf" + FIXES.encode())
    code, out, err = cli(["run", EXAMPLE, "--fixes", fx, *FAST, "-o", tmp_path / "out"], capsys)
    assert code == 0, err
    assert "\ufeff" not in out + err


def test_recording_with_bom_is_detected(tmp_path, capsys):
    p = tmp_path / "imu.csv"
    p.write_bytes(b"\xef\xbb\xbf" + _imu_csv(tmp_path, "x.csv").read_bytes())
    code, out, err = cli(["info", p], capsys)
    assert code == 0, err
    assert "generic-csv" in out and "\ufeff" not in out


def test_recording_not_utf8(tmp_path, capsys):
    p = tmp_path / "imu.csv"
    p.write_bytes(("# source: caf\xe9\n" + IMU_HEADER + "0,0,0,9.81,0,0,0\n0.01,0,0,9.81,0,0,0\n").encode("latin-1"))
    code, _, err = cli(["info", p, "--format", "generic-csv"], capsys)
    assert_one_line_error(code, err, str(p), "UTF-8")


@pytest.mark.parametrize("folder, name, fmt", [
    ("rtklib-gnss-imu/drive_0708", "gnss_1934_sf.pos", None),
    ("ms-indoor-2.0", "site1_F1_5dd9efa7c5b77e0006b17367.txt", "ms-indoor"),
    ("furseal-trackreconstruction", "rawdata.csv", "furseal"),
])
def test_dataset_readers_refuse_non_utf8(tmp_path, capsys, datasets, folder, name, fmt):
    """A non-UTF-8 byte in the RTKLIB, ms-indoor or fur-seal files is named, not replaced by U+FFFD
    and read on (those readers decoded with errors="replace")."""
    src = (datasets / folder / name).read_bytes()
    lines = src.split(b"\n")
    lines[min(30, len(lines) - 2)] += b" caf\xe9"  # a Latin-1 byte late in the file
    p = tmp_path / name
    p.write_bytes(b"\n".join(lines))
    if name.endswith(".pos"):
        with pytest.raises(navinterp.NavinterpError, match="UTF-8"):
            navinterp.read_fixes(p)
        return
    args = ["info", p] + (["--format", fmt] if fmt else [])
    code, _, err = cli(args, capsys)
    assert_one_line_error(code, err, str(p), "UTF-8")


def test_board_toml_not_utf8(tmp_path, capsys, board_log):
    log, rate = board_log
    toml = tmp_path / "board.toml"
    toml.write_bytes(b'name = "B\xf6rd"\n')
    code, _, err = cli(["info", log, "--rate", rate, "--board", toml], capsys)
    assert_one_line_error(code, err, str(toml), "UTF-8")


def test_board_toml_not_toml(tmp_path, capsys, board_log):
    log, rate = board_log
    toml = tmp_path / "board.toml"
    toml.write_text("[adc\nbits = \n")
    code, _, err = cli(["info", log, "--rate", rate, "--board", toml], capsys)
    assert_one_line_error(code, err, str(toml), "TOML")


def test_gaitmap_not_utf8(tmp_path, capsys):
    p = tmp_path / "imu_sample.csv"
    p.write_bytes(b"sensor,left_sensor\naxis,acc_x\n0,1.0\n1,\xff\n")
    code, _, err = cli(["info", p, "--format", "gaitmap-example"], capsys)
    assert_one_line_error(code, err, str(p), "UTF-8")


# ------------------------------------------------------------------ output paths


def test_output_below_a_file(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    code, _, err = cli(["run", EXAMPLE, *FAST, "-o", f / "sub"], capsys)
    assert_one_line_error(code, err, str(f))


def test_output_is_dev_null(tmp_path, capsys):
    code, _, err = cli(["run", EXAMPLE, *FAST, "-o", "/dev/null"], capsys)
    assert_one_line_error(code, err, "/dev/null")
    code, _, err = cli(["convert", EXAMPLE, "-o", "/dev/null"], capsys)
    assert_one_line_error(code, err, "/dev/null")
    assert Path("/dev/null").exists() and not Path("/dev/null").is_file()


def test_convert_into_a_missing_folder(tmp_path, capsys):
    target = tmp_path / "missing_dir" / "x.csv"
    code, _, err = cli(["convert", EXAMPLE, "-o", target], capsys)
    assert_one_line_error(code, err, "missing_dir")
    assert not target.parent.exists()


def test_convert_onto_a_folder(tmp_path, capsys):
    (tmp_path / "x.csv").mkdir()
    code, _, err = cli(["convert", EXAMPLE, "-o", tmp_path / "x.csv"], capsys)
    assert_one_line_error(code, err, "x.csv", "folder")


def test_convert_fixes_output_without_fixes_writes_nothing(tmp_path, capsys):
    rec = _imu_csv(tmp_path, "imu.csv")
    code, _, err = cli(["convert", rec, "-o", tmp_path / "out.csv", "--fixes-output", tmp_path / "f.csv"], capsys)
    assert_one_line_error(code, err, str(rec), "no fixes")
    assert not (tmp_path / "out.csv").exists() and not (tmp_path / "f.csv").exists()


def test_report_name_taken_by_a_folder_refused_before_writing(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "report.html").mkdir(parents=True)
    code, _, err = cli(["run", EXAMPLE, *FAST, "-o", out, "--report", "--overwrite"], capsys)
    assert_one_line_error(code, err, "report.html", "folder")
    assert sorted(p.name for p in out.iterdir()) == ["report.html"]


def test_foreign_folder_needs_overwrite(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    code, _, err = cli(["run", EXAMPLE, *FAST, "-o", out], capsys)
    assert_one_line_error(code, err, str(out), "notes.txt", "--overwrite")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    code, _, err = cli(["run", EXAMPLE, *FAST, "-o", out, "--overwrite"], capsys)
    assert code == 0, err
    assert (out / "notes.txt").read_text() == "mine"


def test_previous_set_replaced_as_a_whole(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli(["run", EXAMPLE, *FAST, "-o", out, "--report"], capsys)[0] == 0
    assert (out / "report.html").exists()
    code, _, err = cli(["run", EXAMPLE, *FAST, "-o", out], capsys)  # no --overwrite needed
    assert code == 0, err
    assert not (out / "report.html").exists()  # the old set's report went with it
    files = json.loads((out / "manifest.json").read_text())["files"]
    assert sorted(files) == sorted(p.name for p in out.iterdir() if p.name != "manifest.json")


def test_input_inside_the_output_set_refused(tmp_path, capsys, board_log):
    _, rate = board_log
    sim = tmp_path / "sim"
    assert cli(["simulate", "thesis-walk", "-o", sim, "--seed", "1"], capsys)[0] == 0
    before = (sim / "board.log").read_bytes()
    code, _, err = cli(["run", sim / "board.log", "--rate", rate, "--fixes", sim / "fixes.csv", *FAST, "-o", sim],
                       capsys)
    assert_one_line_error(code, err, "board.log", "output set")
    assert (sim / "board.log").read_bytes() == before
    # a previous run's path.csv given as input to a run into the same folder
    out = tmp_path / "out"
    assert cli(["run", EXAMPLE, *FAST, "-o", out], capsys)[0] == 0
    code, _, err = cli(["run", out / "path.csv", *FAST, "-o", out, "--overwrite"], capsys)
    assert_one_line_error(code, err, "path.csv", "output set")


# ------------------------------------------------------------------ sigma


@pytest.mark.parametrize("sigma", ["0", "nan", "1e-300", "-1", "inf", "-inf"])
def test_fix_sigma_option(tmp_path, capsys, sigma):
    code, _, err = cli(["run", EXAMPLE, *FAST, "--fix-sigma", sigma, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, "--fix-sigma")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("sigma", ["0", "1e-300", "-1", "1e-7", "inf"])
def test_sigma_in_the_fixes_file(tmp_path, capsys, sigma):
    fx = tmp_path / "fixes.csv"
    fx.write_text(FIXES.replace("30,5,3,0,0.1", f"30,5,3,0,{sigma}"))
    code, _, err = cli(["run", EXAMPLE, "--fixes", fx, *FAST, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, str(fx), "line 3", "sigma")


def test_sigma_in_api_fixes(capsys):
    ds = navinterp.read(EXAMPLE)
    f = ds.fixes.select(ds.fixes.t >= 0)
    f.sigma = np.full((len(f), 3), 1e-300)
    with pytest.raises(navinterp.NavinterpError, match=r"fix 0 .*at least 1e-06 m"):
        interpolate(ds.recording, f, "straight-line")
    with pytest.raises(navinterp.NavinterpError, match="fix_sigma_m = 0"):
        interpolate(ds.recording, ds.fixes.select(ds.fixes.t >= 0), "straight-line", fix_sigma_m=0.0)


# ------------------------------------------------------------------ geodetic


@pytest.mark.parametrize(("lat", "lon", "what"), [(1000, 8, "latitude"), (47, 711.5, "longitude"),
                                                  (-90.5, 8, "latitude"), (47, -180.01, "longitude")])
def test_geodetic_fix_out_of_range(tmp_path, capsys, lat, lon, what):
    fx = tmp_path / "fixes.csv"
    fx.write_text(GEO_FIXES.format(lat=lat, lon=lon))
    code, _, err = cli(["run", EXAMPLE, "--fixes", fx, *FAST, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, str(fx), "line 2", what)


def test_geodetic_origin_line_out_of_range(tmp_path, capsys):
    fx = tmp_path / "fixes.csv"
    fx.write_text("# origin: 95, 8, 400\n" + GEO_FIXES.format(lat=47, lon=8))
    code, _, err = cli(["run", EXAMPLE, "--fixes", fx, *FAST, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, str(fx), "origin", "latitude")


@pytest.mark.parametrize("origin", ["100,200", "nan,nan", "47,8,inf", "47,200", "1_0,8", "47", "a,b"])
def test_origin_option(tmp_path, capsys, origin):
    code, _, err = cli(["run", EXAMPLE, *FAST, "--origin", origin, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, "--origin")
    assert not (tmp_path / "out").exists()  # refused before anything is written


# ------------------------------------------------------------------ time and numbers


@pytest.mark.parametrize("unit", ["count", "raw"])
def test_time_in_counts_refused(tmp_path, capsys, unit):
    p = _imu_csv(tmp_path, "imu.csv", header=IMU_HEADER.replace("t[s]", f"t[{unit}]"))
    code, _, err = cli(["info", p], capsys)
    assert_one_line_error(code, err, str(p), f"t[{unit}]"[:1], unit)


def test_underscore_number_in_a_recording(tmp_path, capsys):
    p = _imu_csv(tmp_path, "imu.csv", n=3)
    p.write_text(p.read_text() + "0.5,1_0,0,9.81,0,0,0\n")
    code, _, err = cli(["info", p], capsys)
    assert_one_line_error(code, err, str(p), "line 5", "acc_x", "1_0")


def test_underscore_number_in_fixes(tmp_path, capsys):
    fx = tmp_path / "fixes.csv"
    fx.write_text(FIXES.replace("30,5,3", "30,1_0,3"))
    code, _, err = cli(["run", EXAMPLE, "--fixes", fx, *FAST, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, str(fx), "line 3", "1_0")


@pytest.mark.parametrize(("option", "value"), [("--rate", "1e300"), ("--rate", "nan"), ("--rate", "inf"),
                                               ("--rate", "0"), ("--rate", "-74"), ("--duration", "nan"),
                                               ("--duration", "-1"), ("--duration", "inf")])
def test_rate_and_duration(capsys, board_log, option, value):
    log, _ = board_log
    code, _, err = cli(["info", log, option, value], capsys)
    assert_one_line_error(code, err, option)


def test_missing_input(tmp_path, capsys):
    code, _, err = cli(["run", tmp_path / "nope.txt", *FAST, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, "nope.txt")
    code, _, err = cli(["info", tmp_path], capsys)
    assert_one_line_error(code, err, str(tmp_path))


# ------------------------------------------------------------------ simulate


@pytest.mark.parametrize(("args", "option"), [(["circle", "--duration", "6"], "--duration"),
                                              (["circle", "--duration", "nan"], "--duration"),
                                              (["circle", "--duration", "inf"], "--duration"),
                                              (["circle", "--duration", "0"], "--duration"),
                                              (["circle", "--seed", "-1"], "--seed"),
                                              (["nosuchpreset"], "nosuchpreset")])
def test_simulate_bad_arguments(tmp_path, capsys, args, option):
    code, _, err = cli(["simulate", *args, "-o", tmp_path / "sim"], capsys)
    assert_one_line_error(code, err, option)
    assert not (tmp_path / "sim").exists()


# ------------------------------------------------------------------ Python API


def test_interpolate_none():
    ds = navinterp.read(EXAMPLE)
    with pytest.raises(navinterp.NavinterpError, match="needs a Recording"):
        interpolate(None, ds.fixes)
    with pytest.raises(navinterp.NavinterpError, match="no fixes given"):
        interpolate(ds.recording, None)
    with pytest.raises(navinterp.NavinterpError, match="needs Fixes"):
        interpolate(ds.recording, "fixes.csv")  # type: ignore[arg-type]


@pytest.mark.parametrize("method", ["straight-line", "parallel-heading", "free-heading", "free-double"])
def test_nan_in_the_accelerometer_named_by_sample_and_time(method):
    ds = navinterp.read(EXAMPLE)
    rec = ds.recording
    rec["accelerometer"].data[2000, 1] = np.nan
    with pytest.raises(navinterp.NavinterpError) as e:
        interpolate(rec, ds.fixes.select(ds.fixes.t >= 0), method)
    msg = str(e.value)
    assert "accelerometer not finite at sample 2000" in msg and f"t = {float(rec.t[2000])!r} s" in msg
    assert str(EXAMPLE) in msg


# ------------------------------------------------------------------ reading output sets back


@pytest.fixture()
def a_set(tmp_path, capsys) -> Path:
    out = tmp_path / "set"
    assert cli(["run", EXAMPLE, *FAST, "-o", out], capsys)[0] == 0
    return out


def _rehash(out: Path) -> None:
    """Make the manifest agree with the files again (a hand-edited set), so that the readers'
    own checks are what refuses the file."""
    from navinterp.export.atomic import sha256

    m = json.loads((out / "manifest.json").read_text())
    for name in m["files"]:
        m["files"][name] = {"sha256": sha256(out / name), "bytes": (out / name).stat().st_size}
    (out / "manifest.json").write_text(json.dumps(m))


def _truncate_whole_rows(p: Path) -> None:
    lines = p.read_text().splitlines(keepends=True)
    p.write_text("".join(lines[: len(lines) // 2]))


def _truncate_mid_row(p: Path) -> None:
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2 + 7])


def _header_only(p: Path) -> None:
    p.write_text("".join(ln for ln in p.read_text().splitlines(keepends=True) if ln.startswith("#"))
                 + "t[s],x[m],y[m],z[m]\n")


def _corrupt_json(p: Path) -> None:
    p.write_text(p.read_text()[:-40])


CORRUPTIONS = {
    "no manifest": ("manifest.json", lambda p: p.unlink(), "no manifest.json"),
    "manifest not JSON": ("manifest.json", _corrupt_json, "manifest"),
    "path.csv missing": ("path.csv", lambda p: p.unlink(), "missing"),
    "path.csv cut on a row": ("path.csv", _truncate_whole_rows, "SHA-256"),
    "path.csv cut mid-row": ("path.csv", _truncate_mid_row, "SHA-256"),
    "path.csv header only": ("path.csv", _header_only, "SHA-256"),
    "calibration.json corrupt": ("calibration.json", _corrupt_json, "SHA-256"),
    "residuals.csv emptied": ("residuals.csv", lambda p: p.write_text(""), "SHA-256"),
}


@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_report_refuses_an_incomplete_set(a_set, capsys, case):
    name, spoil, reason = CORRUPTIONS[case]
    spoil(a_set / name)
    code, _, err = cli(["report", a_set], capsys)
    assert_one_line_error(code, err, str(a_set), reason)
    assert not (a_set / "report.html").exists()


@pytest.mark.parametrize(("name", "spoil", "reason"), [
    ("path.csv", _truncate_mid_row, "path.csv"), ("path.csv", _header_only, "without rows"),
    ("calibration.json", _corrupt_json, "calibration.json"), ("residuals.csv", lambda p: p.write_text(""),
                                                              "residuals.csv")])
def test_report_refuses_bad_files_even_with_a_matching_manifest(a_set, capsys, name, spoil, reason):
    spoil(a_set / name)
    _rehash(a_set)
    code, _, err = cli(["report", a_set], capsys)
    assert_one_line_error(code, err, reason)


def test_report_joins_the_set(a_set, capsys):
    code, _, err = cli(["report", a_set], capsys)
    assert code == 0, err
    assert "report.html" in json.loads((a_set / "manifest.json").read_text())["files"]
    assert cli(["report", a_set], capsys)[0] == 0  # and the set stays consistent when it is rewritten
    code, _, err = cli(["report", a_set, "-o", a_set / "path.csv"], capsys)
    assert_one_line_error(code, err, "path.csv")


# ------------------------------------------------------------------ determinism


def test_identical_runs_give_identical_bytes(tmp_path, capsys, board_log):
    log, rate = board_log
    fixes = log.with_name("fixes.csv")
    dirs = []
    for k in range(2):
        d = tmp_path / f"run{k}"
        args = ["run", log, "--rate", rate, "--fixes", fixes, "--method", "free-strapdown", "-o", d]
        assert cli(args, capsys)[0] == 0
        dirs.append(d)
    names = sorted(p.name for p in dirs[0].iterdir())
    assert "calibration.json" in names and "manifest.json" in names
    assert names == sorted(p.name for p in dirs[1].iterdir())
    for n in names:
        assert (dirs[0] / n).read_bytes() == (dirs[1] / n).read_bytes(), n
    assert "iterations_s" not in (dirs[0] / "calibration.json").read_text()


def test_simulate_twice_identical_bytes(tmp_path, capsys):
    for k in range(2):
        assert cli(["simulate", "thesis-walk", "--seed", "3", "-o", tmp_path / f"s{k}"], capsys)[0] == 0
    names = sorted(p.name for p in (tmp_path / "s0").iterdir())
    assert "manifest.json" in names
    for n in names:
        assert (tmp_path / "s0" / n).read_bytes() == (tmp_path / "s1" / n).read_bytes(), n


# ------------------------------------------------------------------ no traceback, in a real process


@pytest.mark.parametrize("args", [
    ["run", str(EXAMPLE), "--fix-sigma", "nan", "-o", "{tmp}/out"],
    ["convert", str(EXAMPLE), "-o", "{tmp}/missing_dir/x.csv"],
    ["simulate", "circle", "--duration", "6", "-o", "{tmp}/sim"],
])
def test_no_traceback_in_a_subprocess(tmp_path, args):
    r = subprocess.run([sys.executable, "-m", "navinterp", *[a.format(tmp=tmp_path) for a in args]],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


# ------------------------------------------------------------------ Ctrl-C at random moments

SIGINT_TRIES = int(os.environ.get("NAVINTERP_SIGINT_TRIES", "50"))


def _sigint_default() -> None:
    """In the child before it starts: SIGINT to its default. A test suite started in the background
    of a non-interactive shell inherits SIGINT ignored, and a Python started so never turns it into
    KeyboardInterrupt: every run would finish (0 of 50 interrupted)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_never_leaves_a_set_that_report_accepts(tmp_path, capsys):
    """SIGINT `navinterp run` at random moments (the same folder throughout, so that replacing a
    previous set is interrupted too): afterwards `report` either refuses the folder, or the set it
    accepts is byte-identical to an uninterrupted run's."""
    ref = tmp_path / "ref"
    assert cli(["run", EXAMPLE, *FAST, "--report", "-o", ref], capsys)[0] == 0
    expected = {p.name: p.read_bytes() for p in ref.iterdir()}
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "navinterp", "run", str(EXAMPLE), *FAST, "--report", "-o", str(out)]
    t0 = time.perf_counter()
    subprocess.run(cmd, capture_output=True, check=True, timeout=120)
    full = time.perf_counter() - t0
    rng = random.Random(14)
    outcomes = {"finished": 0, "interrupted": 0, "accepted": 0, "refused": 0}
    for _ in range(SIGINT_TRIES):
        started = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_sigint_default)
        time.sleep(rng.uniform(0.3, 1.05) * full)
        p.send_signal(signal.SIGINT)
        _, stderr = p.communicate(timeout=120)
        assert b"Traceback" not in stderr, stderr.decode()
        outcomes["finished" if p.returncode == 0 else "interrupted"] += 1
        if p.returncode == 0:  # it ran faster than the first timing (a cold start, a loaded machine)
            full = min(full, time.perf_counter() - started)
        code, _, err = cli(["report", out, "-o", tmp_path / "r.html"], capsys)
        if code == 0:
            outcomes["accepted"] += 1
            got = {q.name: q.read_bytes() for q in out.iterdir()}
            assert got == expected, "report accepted a set that differs from a complete run's"
        else:
            outcomes["refused"] += 1
            assert_one_line_error(code, err, str(out))
        if rng.random() < 0.3:  # sometimes start from an empty folder again
            shutil.rmtree(out, ignore_errors=True)
    print(f"SIGINT tries: {SIGINT_TRIES}, run {full:.2f} s: {outcomes}")
    assert outcomes["interrupted"] > 0


# ------------------------------------------------------------------ the remaining cases of issue 14


def test_a_three_hour_gap_is_reported(tmp_path, capsys):
    """A 3-hour gap in a recording: `info` lists it, the reader notes it, and the estimators solve the
    pieces on either side apart (tests/estimate/test_gaps.py measures what that is worth)."""
    rows = [f"{i / 100 + (10800 if i >= 100 else 0)!r},0,0,9.81,0,0,0" for i in range(200)]
    p = tmp_path / "gap.csv"
    p.write_text(IMU_HEADER + "\n".join(rows) + "\n")
    code, out, err = cli(["info", p], capsys)
    assert code == 0, err
    assert "gaps:        1 longer than 10x the median interval" in out
    assert "10800 s after sample 99" in out
    ds = navinterp.read(p)
    assert any("1 gap in the recording" in n and "10800 s after sample 99" in n for n in ds.notes), ds.notes
    fx = tmp_path / "fixes.csv"
    fx.write_text("t[s],x[m],y[m],z[m],sigma[m]\n0,0,0,0,0.1\n0.5,1,0,0,0.1\n10801,2,0,0,0.1\n")
    for method in ("straight-line", "free-double"):
        code, out, err = cli(["run", p, "--fixes", fx, "--method", method, "-o", tmp_path / method], capsys)
        assert code == 0, err
        assert "the recording has 1 gap of at least 1 s" in out and "solved in 2 pieces" in out, out
    sol = interpolate(ds.recording, navinterp.read_fixes(fx), "straight-line")
    assert [p["samples"] for p in sol.metadata["pieces"]] == [100, 100]


def test_no_gap_note_on_a_regular_recording():
    ds = navinterp.read(EXAMPLE)
    assert not any("gap" in n for n in ds.notes)


@pytest.mark.parametrize("method", ["free-strapdown", "free-heading", "free-double", "parallel-heading", "smoother",
                                    "straight-line", "auto"])
def test_a_one_sample_recording(tmp_path, capsys, method):
    p = _imu_csv(tmp_path, "one.csv", n=1)
    fx = tmp_path / "fixes.csv"
    fx.write_text("t[s],x[m],y[m],z[m],sigma[m]\n0,0,0,0,0.1\n")
    code, _, err = cli(["run", p, "--fixes", fx, "--method", method, "-o", tmp_path / "out"], capsys)
    assert_one_line_error(code, err, str(p), "1 sample", "at least 3")


@pytest.mark.parametrize("skip", [False, True])
def test_an_empty_board_log_says_it_is_empty(tmp_path, capsys, skip):
    log = tmp_path / "empty.log"
    log.write_bytes(b"")
    code, _, err = cli(["info", log, "--format", "board-log", "--rate", "100", *(["--skip-bad-lines"] * skip)], capsys)
    line = assert_one_line_error(code, err, str(log), "empty file (0 bytes)")
    assert "malformed lines: " not in line


def test_a_board_log_without_a_sample_line_names_its_lines(tmp_path, capsys):
    log = tmp_path / "bad.log"
    log.write_text("hello\n")
    code, _, err = cli(["info", log, "--format", "board-log", "--rate", "100"], capsys)
    assert_one_line_error(code, err, str(log), "no valid sample line", "line 1: 1 fields, expected 12")


THESIS_TOML = (Path(navinterp.__file__).parent / "boards" / "thesis.toml").read_text()
BAD_BOARD_CONSTANTS = [
    ("volts_per_count = 0.0006103515625", "volts_per_count = 0", "adc.volts_per_count", "> 0"),
    ("volts_per_count = 0.0006103515625", "volts_per_count = -1e-3", "adc.volts_per_count", "> 0"),
    ("volts_per_count = 0.0006103515625", "volts_per_count = nan", "adc.volts_per_count", "finite"),
    ("bits = 12", "bits = 0", "adc.bits", "1..12"),
    ("bits = 12", "bits = 16", "adc.bits", "1..12"),
    ("bits = 12", "bits = 11.5", "adc.bits", "integer"),
    ("supply_v = 2.597", "supply_v = 0", "temperature.supply_v", "> 0"),
    ("supply_v = 2.597", "supply_v = inf", "temperature.supply_v", "finite"),
    ("ground_offset_v = 0.613", "ground_offset_v = -inf", "temperature.ground_offset_v", "finite"),
    ("calibration_counts = 2261.0136", "calibration_counts = 5000", "temperature.calibration_counts", "0..4095"),
    ("column = 1", "column = 0", "temperature.column", ">= 1"),
    ("columns = { x = 3, y = 2, z = 4 }", "columns = { x = 3.5, y = 2, z = 4 }", "accelerometer.columns.x",
     "integer"),
    ("columns = { x = 3, y = 2, z = 4 }", "columns = { x = 13, y = 2, z = 4 }", "13", "12 columns"),
    ("columns = [8, 9]", "columns = [8, 20]", "20", "12 columns"),
    ("scale_si_per_count = 0.0700475", "scale_si_per_count = 0", "accelerometer.scale_si_per_count", "not be 0"),
    ("scale_si_per_count = 0.0700475", "scale_si_per_count = nan", "accelerometer.scale_si_per_count", "finite"),
    ("temperature_coefficient = 1.6042417e-5", "temperature_coefficient = inf",
     "accelerometer.temperature_coefficient", "finite"),
    ("zero_counts = { x = 2048.0, y = 2048.0, z = 2048.0 }", "zero_counts = { x = nan, y = 2048.0, z = 2048.0 }",
     "accelerometer.zero_counts.x", "finite"),
    ("signs = { x = 1, y = 1, z = 1 }", "signs = { x = 0, y = 1, z = 1 }", "signs.x", "1 or -1"),
    ("# rate_hz = 74.45", "rate_hz = 0", "rate_hz", "> 0"),
    ("# rate_hz = 74.45", "rate_hz = inf", "rate_hz", "finite"),
]


@pytest.mark.parametrize(("old", "new", "key", "why"), BAD_BOARD_CONSTANTS, ids=[c[1] for c in BAD_BOARD_CONSTANTS])
def test_impossible_board_constants_refused_when_loaded(tmp_path, capsys, board_log, old, new, key, why):
    log, rate = board_log
    assert old in THESIS_TOML
    toml = tmp_path / "board.toml"
    toml.write_text(THESIS_TOML.replace(old, new, 1))
    code, _, err = cli(["info", log, "--rate", rate, "--board", toml], capsys)
    assert_one_line_error(code, err, str(toml), key, why)


@pytest.mark.parametrize("method", ["free-heading", "parallel-heading", "smoother", "free-strapdown"])
def test_nan_in_the_magnetometer_named(method):
    ds = navinterp.read(EXAMPLE)
    rec = ds.recording
    rec["magnetometer"].data[1500, 0] = np.nan
    with pytest.raises(navinterp.NavinterpError, match=r"magnetometer not finite at sample 1500 \(t = "):
        interpolate(rec, ds.fixes.select(ds.fixes.t >= 0), method, history=False)


# ------------------------------------------------------------------ generated bad inputs, end to end

NOT_NUMBERS = ["abc", "1_0", "1e", "--1", "0x10", "1.2.3", "1,5", "½", "+-2", "1e5e5"]
NOT_HEX = ["G00", "1000", "FFFF", "-1", "1 2", "0x1", "", "zz", "1.5", "ÿ"]
BAD_OPTIONS = [("--rate", v) for v in ("0", "-5", "nan", "inf", "1e300", "abc", "1_0")] + \
              [("--duration", v) for v in ("0", "-1", "nan", "inf", "abc")]


def _generated_cases(d: Path, board: Path, rate: float) -> list[tuple[str, list, list[str]]]:
    """Bad inputs made by corrupting one field of a valid file at a time (every column, three rows,
    every token above), and bad option values: (name, command line, what the error must name)."""
    cases: list[tuple[str, list, list[str]]] = []
    header = IMU_HEADER.strip().split(",")
    rows = [[f"{i / 100!r}", "0", "0", "9.81", "0", "0", "0"] for i in range(20)]
    for r in (0, 7, 19):
        for c, name in enumerate(header):
            for k, tok in enumerate(NOT_NUMBERS[:5] if c else NOT_NUMBERS):
                bad = [row[:] for row in rows]
                bad[r][c] = tok
                p = d / f"imu_{r}_{c}_{k}.csv"
                p.write_text(IMU_HEADER + "\n".join(",".join(x) for x in bad) + "\n")
                cases.append((f"csv row {r} {name} {tok!r}", ["info", p, "--format", "generic-csv"],
                              [str(p), f"line {r + 2}"]))
    fx_rows = [["1.0", "0", "0", "0", "0.1"], ["30", "5", "3", "0", "0.1"], ["58", "1", "1", "0", "0.1"]]
    fx_header = "t[s],x[m],y[m],z[m],sigma[m]"
    for r in range(3):
        for c, name in enumerate(fx_header.split(",")):
            toks = NOT_NUMBERS + (["0", "-1", "inf", "1e-300"] if name == "sigma[m]" else ["inf"] if c else ["nan"])
            for k, tok in enumerate(toks):
                bad = [row[:] for row in fx_rows]
                bad[r][c] = tok
                p = d / f"fixes_{r}_{c}_{k}.csv"
                p.write_text(fx_header + "\n" + "\n".join(",".join(x) for x in bad) + "\n")
                cases.append((f"fixes row {r} {name} {tok!r}",  # info lists bad lines; run refuses them
                              ["run", EXAMPLE, "--fixes", p, *FAST, "-o", d / "out"], [str(p), f"line {r + 2}"]))
    lines = board.read_text().splitlines(keepends=True)[:40]
    for r in (3, 20):
        for field in (0, 5, 11):
            for k, tok in enumerate(NOT_HEX):
                bad = lines[:]
                fields = bad[r].rstrip("\r\n").split(",")
                fields[field] = tok
                bad[r] = ",".join(fields) + "\n"
                p = d / f"board_{r}_{field}_{k}.log"
                p.write_text("".join(bad))
                cases.append((f"board line {r + 1} field {field + 1} {tok!r}",
                              ["info", p, "--format", "board-log", "--rate", rate], [str(p), f"line {r + 1}"]))
    for k, (old, new, key, _) in enumerate(BAD_BOARD_CONSTANTS):
        p = d / f"board_{k}.toml"
        p.write_text(THESIS_TOML.replace(old, new, 1))
        cases.append((f"board toml {new}", ["info", board, "--rate", rate, "--board", p], [str(p), key]))
    for option, value in BAD_OPTIONS:
        cases.append((f"info {option} {value}", ["info", board, option, value], [option]))
    for value in ("0", "-1", "nan", "inf", "1e-300", "abc", "1_0"):
        cases.append((f"run --fix-sigma {value}", ["run", EXAMPLE, *FAST, "--fix-sigma", value, "-o", d / "o"],
                      ["--fix-sigma"]))
    for option, value in [("--seed", "1_0"), ("--seed", "-1"), ("--seed", "x"), ("--duration", "1_0"),
                          ("--duration", "nan")]:
        cases.append((f"simulate {option} {value}", ["simulate", "circle", option, value, "-o", d / "sim"], [option]))
    return cases


def test_generated_bad_inputs_end_to_end(tmp_path, capsys, board_log):
    """Over 300 generated bad inputs through the command line: each ends in exit 2 and one line
    `navinterp: error: ...` naming the file and line (or the option), never a traceback."""
    log, rate = board_log
    cases = _generated_cases(tmp_path, log, rate)
    failures = []
    for name, args, names in cases:
        code, _, err = cli(args, capsys)  # a traceback fails the test right here
        line = err.strip()
        if code != 2 or "\n" in line or not line.startswith("navinterp: error: ") or \
                not all(n in line for n in names):
            failures.append(f"{name}: exit {code}: {err.strip()[:300]}")
    print(f"generated bad inputs: {len(cases)}, failures: {len(failures)}")
    assert len(cases) >= 300
    assert not failures, f"{len(failures)} of {len(cases)}:\n" + "\n".join(failures[:40])


def test_a_ctrl_c_python_cannot_raise_is_raised_again(capsys, monkeypatch):
    """A KeyboardInterrupt in a callback Python cannot raise from (an import lock's weakref callback:
    "Exception ignored in … Traceback" on stderr in one of 50 SIGINTs of the test above, the command
    then carrying on) is raised again in the main thread, where `run` says "aborted"; any other
    unraisable exception still goes to Python's own hook."""
    from navinterp.errors import interrupt_again_when_unraisable

    class Raises:  # a finaliser's exception is unraisable: Python hands it to sys.unraisablehook
        def __init__(self, error: BaseException):
            self.error = error

        def __del__(self):
            raise self.error

    monkeypatch.setattr(sys, "unraisablehook", interrupt_again_when_unraisable)
    # Python's own SIGINT handler, as a command started from a terminal has: a suite started in the
    # background of a non-interactive shell inherits SIGINT ignored, and an ignored SIGINT cannot interrupt
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            Raises(KeyboardInterrupt())
            for _ in range(1000):  # the main thread's next bytecodes raise it
                time.sleep(0.001)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert capsys.readouterr().err == ""
    Raises(ValueError("boom"))
    err = capsys.readouterr().err
    assert "Exception ignored" in err and "ValueError: boom" in err

