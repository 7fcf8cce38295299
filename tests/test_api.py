"""The top-level API: `navinterp.interpolate` (what `navinterp run` does, step for step),
`navinterp.orient`, `navinterp.Solution` with `columns`/`to_pandas`/`write`; fixes at the
recording's edges handled alike by every method; errors in the `--method` names; options a method
does not take; the README's "From Python" example runs."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import navinterp
from navinterp.cli import run
from navinterp.estimate.edges import edge_tolerance, fixes_inside
from navinterp.estimate.method_options import accepted_options
from navinterp.estimate.methods import METHODS
from navinterp.model import Fixes

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "ms-indoor-walk" / "site1_F1_5dd9efa7c5b77e0006b17367.txt"
THESIS_RATE = 74.44736842105263  # the simulated thesis walk's rate: 2829 lines, last sample at 37.98656769 s


@pytest.fixture(scope="module")
def thesis_walk(tmp_path_factory):
    from navinterp.sim import presets

    out = tmp_path_factory.mktemp("thesis-walk")
    presets.write(presets.run(presets.scenario("thesis-walk"), seed=3), out)
    return out / "board.log"


@pytest.fixture(scope="module")
def example():
    ds = navinterp.read(EXAMPLE)
    return ds.recording, ds.fixes


def _fixes(t, x):
    t = np.asarray(t, float)
    zero = np.zeros(len(t))
    return Fixes(t=t, position=np.column_stack([x, zero, zero]), sigma=np.full((len(t), 3), 0.05))


def test_the_top_level_names():
    from navinterp.attitude.orientation import orient
    from navinterp.estimate import methods
    from navinterp.estimate import solution as old

    assert navinterp.interpolate is methods.interpolate
    assert navinterp.orient is orient
    assert navinterp.Solution is old.Solution and navinterp.Parameter is old.Parameter
    assert {"interpolate", "orient", "Solution"} <= set(navinterp.__all__)
    assert {"interpolate", "orient"} <= set(dir(navinterp))
    with pytest.raises(AttributeError):
        navinterp.no_such_thing  # noqa: B018


# ------------------------------------------------------------------------------------ fixes at the edges
def test_end_fix_written_to_the_microsecond_is_taken_at_the_last_sample(thesis_walk):
    rec = navinterp.read(thesis_walk, rate=THESIS_RATE).recording
    assert rec.t[-1] == pytest.approx(37.98656769, abs=1e-8)
    fixes = _fixes([0.0, 16.0, 37.986568], [0.0, 10.0, 0.0])
    for method in ("parallel-double", "free-double", "straight-line"):
        sol = navinterp.interpolate(rec, fixes, method, history=False)
        assert sol.fixes.t[-1] == rec.t[-1]
        assert len(sol.fixes) == 3
        assert any("the fix at 37.986568 s" in n and "taken at its last sample" in n for n in sol.notes), sol.notes
        assert sol.metadata["fix_edges"]["moved"] == [(37.986568, rec.t[-1])]


def test_board_log_end_fix_at_its_duration_is_taken_at_the_last_sample(thesis_walk, tmp_path):
    rec = navinterp.read(thesis_walk, duration=38.0).recording
    dt = 38.0 / len(rec)
    assert rec.t[-1] == pytest.approx(38.0 - dt)
    fixes = _fixes([0.0, 16.0, 38.0], [0.0, 10.0, 0.0])
    for method in ("parallel-double", "free-double", "straight-line"):
        sol = navinterp.interpolate(rec, fixes, method, history=False)
        assert sol.fixes.t[-1] == rec.t[-1] and len(sol.fixes) == 3, method
        assert any("the log's span ends one sample interval after it" in n for n in sol.notes)
    # the command line, with a fixes file, does the same
    fx = tmp_path / "fixes.csv"
    navinterp.export.write_fixes(fixes, fx)
    assert run(["run", str(thesis_walk), "--duration", "38", "--fixes", str(fx), "--method", "parallel-double",
                "-o", str(tmp_path / "out")]) == 0


def test_fixes_far_outside_are_dropped_with_a_note_by_every_named_method(example):
    rec, fixes = example  # the first waypoint is 0.113 s before the data
    assert fixes.t[0] < rec.t[0] - edge_tolerance(rec)
    for method in ("straight-line", "fit-tracks", "gundog", "parallel-heading"):
        sol = navinterp.interpolate(rec, fixes, method, speed_m_s=1.0) if method in ("fit-tracks", "gundog") \
            else navinterp.interpolate(rec, fixes, method)
        assert len(sol.fixes) == len(fixes) - 1
        assert any("1 of 13 fixes lie outside the recording" in n and "-0.113 s" in n for n in sol.notes), method


def test_edge_tolerance_and_its_limits():
    t = np.arange(0.0, 1.0, 0.1)
    from navinterp.model import Channel, Recording

    rec = Recording(t, {"accelerometer": Channel("accelerometer", np.zeros((10, 3)), "m/s^2", ("x", "y", "z"))})
    assert edge_tolerance(rec) == pytest.approx(0.2)  # two sample intervals
    used, notes, rec_ = fixes_inside(rec, _fixes([-0.19, 0.5, 1.05], [0, 1, 2]))
    assert used.t.tolist() == [0.0, 0.5, 0.9] and len(notes) == 2
    assert "the fix at -0.19 s, 190 ms outside the recording, is taken at its first sample" in notes[0]
    used, notes, rec_ = fixes_inside(rec, _fixes([-0.21, 0.5, 1.11], [0, 1, 2]))  # beyond two intervals
    assert used.t.tolist() == [0.5] and rec_["dropped"] == [-0.21, 1.11]
    assert "2 of 3 fixes lie outside the recording" in notes[-1] and "-0.21 s, 1.11 s" in notes[-1]
    # a 1 Hz tag: a GPS fix 0.2 s before its first sample is taken there; at most 1 s, even at 0.2 Hz
    tag = Recording(np.arange(0.0, 60.0, 1.0), {})
    used, notes, _ = fixes_inside(tag, _fixes([-0.2, 30.0], [0, 1]))
    assert used.t.tolist() == [0.0, 30.0]
    slow = Recording(np.arange(0.0, 60.0, 5.0), {})
    assert edge_tolerance(slow) == 1.0
    # a fix already at the first sample: the one just before it is not moved onto it (it is dropped)
    used, _, rec_ = fixes_inside(rec, _fixes([-0.01, 0.0, 0.5], [0, 1, 2]))
    assert used.t.tolist() == [0.0, 0.5] and rec_["dropped"] == [-0.01]
    # 1 ms at least, for fast recordings
    fast = Recording(np.arange(0, 1, 1e-4), {})
    assert edge_tolerance(fast) == 1e-3
    with pytest.raises(navinterp.NavinterpError, match=r"none of the 2 fixes .* lies within the recording"):
        fixes_inside(rec, _fixes([5.0, 6.0], [0, 1]))


def test_too_few_left_inside_names_the_dropped_ones(thesis_walk):
    rec = navinterp.read(thesis_walk, duration=38.0).recording
    with pytest.raises(navinterp.NavinterpError) as e:
        navinterp.interpolate(rec, _fixes([0.0, 16.0, 45.0], [0.0, 10.0, 0.0]), "parallel-double")
    assert "parallel-double needs fixes at 3 or more distinct times" in str(e.value)
    assert "1 of 3 fixes lie outside the recording" in str(e.value) and "45 s" in str(e.value)


# --------------------------------------------------------------------------------- run = interpolate
def test_run_writes_what_interpolate_gives(example, tmp_path, capsys):
    rec, fixes = example
    sol = navinterp.interpolate(rec, fixes, "parallel-double")
    assert "parameter_history" in sol.metadata  # as `run` gives the report
    assert run(["run", str(EXAMPLE), "--method", "parallel-double", "-o", str(tmp_path / "cli")]) == 0
    sol.write(tmp_path / "api")
    for name in ("path.csv", "residuals.csv"):
        strip = lambda p: [ln for ln in p.read_text().splitlines() if "version" not in ln]  # noqa: E731
        assert strip(tmp_path / "cli" / name) == strip(tmp_path / "api" / name), name
    back = navinterp.export.read_solution(tmp_path / "api")
    np.testing.assert_array_equal(back.position, sol.position)
    assert navinterp.interpolate(rec, fixes, "parallel-double", history=False).metadata.get("parameter_history") is None


def test_columns_and_to_pandas(example, monkeypatch):
    rec, fixes = example
    sol = navinterp.interpolate(rec, fixes, "straight-line")
    cols = sol.columns()
    assert list(cols)[:10] == ["t[s]", "x[m]", "y[m]", "z[m]", "vx[m/s]", "vy[m/s]", "vz[m/s]", "sigma_x[m]",
                               "sigma_y[m]", "sigma_z[m]"]
    np.testing.assert_array_equal(cols["y[m]"], sol.position[:, 1])
    np.testing.assert_array_equal(cols["extrapolated"], sol.extrapolated)
    # to_pandas hands those columns to pandas.DataFrame (pandas is not a dependency: a stand-in here)
    seen = {}
    fake = types.ModuleType("pandas")
    fake.DataFrame = lambda data: seen.setdefault("data", data)
    monkeypatch.setitem(sys.modules, "pandas", fake)
    data = sol.to_pandas()
    assert list(data) == list(cols) and data["extrapolated"].dtype == bool
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="needs pandas"):
        sol.to_pandas()


def test_to_pandas_with_pandas(example):
    pd = pytest.importorskip("pandas")
    sol = navinterp.interpolate(*example, "straight-line")
    df = sol.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(sol.t) and "sigma_x[m]" in df


# ------------------------------------------------------------------------------ names and options
@pytest.mark.parametrize("method", ["fit-tracks", "gundog", "parallel-heading", "free-heading"])
def test_errors_use_the_method_names(method, example):
    rec, fixes = example
    with pytest.raises(navinterp.NavinterpError) as e:
        navinterp.interpolate(rec, fixes.select(slice(1, 2)), method, speed_m_s=1.0) if method in (
            "fit-tracks", "gundog") else navinterp.interpolate(rec, fixes.select(slice(1, 2)), method)
    assert str(e.value).startswith(f"{method}"), str(e.value)
    for internal in ("dead-reckoning-linear", "rotate-scale", "heading-integration"):
        assert internal not in str(e.value)


def test_an_option_a_method_does_not_take_is_named(example):
    rec, fixes = example
    with pytest.raises(navinterp.NavinterpError) as e:
        navinterp.interpolate(rec, fixes, "straight-line", imu_grade="consumer")
    msg = str(e.value)
    assert msg.startswith("straight-line takes no option 'imu_grade'; its options are: ")
    assert "assumed_speed_m_s=None" in msg and "fix_sigma_m=0.5" in msg
    with pytest.raises(navinterp.NavinterpError, match="parallel-double takes no option 'speed_m_s'"):
        navinterp.interpolate(rec, fixes, "parallel-double", speed_m_s=1.0)
    with pytest.raises(navinterp.NavinterpError, match="no method takes option 'colour'"):
        navinterp.interpolate(rec, fixes, "auto", colour="red")


def test_every_method_states_its_options():
    for name in METHODS:
        opts = accepted_options(name)
        assert opts is not None and "fix_sigma_m" in opts, name


def test_auto_passes_the_options_to_the_candidates_that_take_them(example, monkeypatch):
    from navinterp.estimate import methods

    rec, fixes = example
    calls = []
    real = methods._fit_variant

    def spy(recording, fx, name, spec):
        calls.append((name, dict(spec.get("options", {}))))
        return real(recording, fx, name, spec)

    monkeypatch.setattr(methods, "_fit_variant", spy)
    monkeypatch.setitem(methods.MAX_CV_SAMPLE_FOLDS, "free-strapdown", 0)  # keep it quick
    sol = navinterp.interpolate(rec, fixes, "auto", speed_m_s=0.8, segment_bias=False, history=False)
    by_name = {}
    for name, opts in calls:
        by_name.setdefault(name, []).append(opts)
    # the cross-validation (several folds each) ran every candidate with the options its method takes
    assert len(by_name["straight-line"]) > 1 and all("segment_bias" not in o for o in by_name["straight-line"])
    assert all(o["speed_m_s"] == 0.8 for o in by_name["gundog (1 m/s)"])  # the user's value wins over the variant's
    assert all(o.get("segment_bias") is False and "speed_m_s" not in o for o in by_name["parallel-double"])
    assert all(o.get("speed_m_s") == 0.8 for o in by_name["gundog (step activity, gyro heading)"])
    assert sol.notes[0].startswith("method auto chose")
    # an option the winner does not take is named with the candidates that took it
    winner = accepted_options(sol.method.split(" (")[0])
    for k in ("speed_m_s", "segment_bias"):
        said = any(n.startswith(f"option {k!r} is not one of") for n in sol.notes)
        assert said == (k not in winner), (k, sol.method)


def test_fix_sigma_help_states_each_methods_default():
    from navinterp.estimate.cli import FIX_SIGMA_HELP

    for name in METHODS:
        default = accepted_options(name)["fix_sigma_m"]
        m = re.search(rf"(\d+(?:\.\d+)?) m for [^;.]*\b{re.escape(name)}\b", FIX_SIGMA_HELP)
        assert m, f"{name} missing from --fix-sigma help"
        assert float(m.group(1)) == default, name


# --------------------------------------------------------------------------------- the README example
def test_the_readme_from_python_example_runs(tmp_path, monkeypatch):
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    code = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(code) == 1
    monkeypatch.chdir(REPO)
    code = code[0].replace('"out/python-example"', repr(str(tmp_path / "out")))
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert (tmp_path / "out" / "path.csv").exists() and (tmp_path / "out" / "calibration.json").exists()
    assert isinstance(namespace["sol"], navinterp.Solution)


def test_the_readme_from_python_example_type_checks(tmp_path):
    """A user's mypy accepts the README example as written (`Dataset.fixes` may be None: `interpolate`
    takes it and says so at run time)."""
    import subprocess
    import sys

    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    (tmp_path / "example.py").write_text(re.findall(r"```python\n(.*?)```", section, re.S)[0])
    r = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--config-file", "/dev/null",
                        str(tmp_path / "example.py")], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_interpolate_without_fixes_says_so():
    ds = navinterp.read(REPO / "examples/ms-indoor-walk/site1_F1_5dd9efa7c5b77e0006b17367.txt")
    with pytest.raises(navinterp.NavinterpError, match="no fixes given"):
        navinterp.interpolate(ds.recording, None)
