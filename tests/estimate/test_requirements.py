"""The method contract: each method's requirements (channels and fix counts its fit code checks),
told before fitting by `interpolate`/`navinterp run` and used by `auto` to skip candidates."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import navinterp
from navinterp.cli import run
from navinterp.estimate.double_integration import Options
from navinterp.estimate.methods import METHODS, explain, interpolate
from navinterp.estimate.requirements import Requirements
from navinterp.model import Channel, Fixes, Recording

EXAMPLE = Path(__file__).resolve().parents[2] / "examples/ms-indoor-walk/site1_F1_5dd9efa7c5b77e0006b17367.txt"
XYZ = ("x", "y", "z")
NO_MAG_GYRO = "no magnetometer: the gyro's heading, relative to the start, its offset solved from the fixes"


def _recording(*channels: str) -> Recording:
    """10 s at 100 Hz of a board at rest (so double integration needs 3 fix times, not 4)."""
    t = np.arange(0.0, 10.0, 0.01)
    data = {"accelerometer": (np.tile([0.0, 0.0, 9.80665], (len(t), 1)), "m/s^2"),
            "gyroscope": (np.zeros((len(t), 3)), "rad/s"),
            "magnetometer": (np.tile([20.0, 0.0, -40.0], (len(t), 1)), "uT")}
    return Recording(t, {c: Channel(c, data[c][0], data[c][1], XYZ) for c in channels})


def _fixes(n: int) -> Fixes:
    t = np.linspace(0.0, 9.0, n) if n > 1 else np.array([0.0])
    return Fixes(t, np.column_stack([t, 0.5 * t, np.zeros(n)]), np.full((n, 3), 0.05))


def _req(method: str, rec: Recording, fixes: Fixes, **options) -> Requirements:
    return METHODS[method].requirements(rec, fixes, options)


def test_every_method_states_its_options_types_and_requirements():
    for m in METHODS.values():
        assert m.options_type and all(hasattr(c, "__dataclass_fields__") for c in m.options_type)
        assert isinstance(m.requirements(_recording("accelerometer"), _fixes(2)), Requirements)
    assert [c.__name__ for c in METHODS["free-strapdown"].options_type] == ["Options", "StrapdownOptions"]


def test_without_magnetometer():
    rec, two = _recording("accelerometer", "gyroscope"), _fixes(2)
    three_xyz = "fixes at 3 or more distinct times on x, y, z (2 given: 0 s, 9 s)"
    assert _req("parallel-double", rec, two) == Requirements((three_xyz,))
    assert _req("free-strapdown", rec, two) == Requirements(
        (three_xyz,), ("no magnetometer: no compass equations; the heading from the gyro and the fixes alone",))
    # not at rest: the start velocity is an unknown too, 4 times
    assert _req("free-double", rec, _fixes(3), start_at_rest=False).missing == (
        "fixes at 4 or more distinct times on x, y, z (3 given: 0 s, 4.5 s, 9 s) — 4, not 3, as the recording does "
        "not start at rest: its start velocity is unknown too",)
    assert _req("smoother", rec, two) == Requirements((), ("no magnetometer: heading by hypotheses, resolved by the "
                                                           "fixes",))
    assert _req("parallel-heading", rec, two) == Requirements((), (NO_MAG_GYRO,))
    # speed from the accelerometer: 6 unknowns without a prior, 3 fixes with x and y
    assert _req("parallel-heading", rec, two, speed="accelerometer").missing == (
        "fixes with both x and y at 3 or more distinct times (2 given: 0 s, 9 s)",)
    # a current has a prior (1 m/s): still 2
    assert _req("parallel-heading", rec, two, current=True).ok
    assert _req("gundog", rec, two).missing == ("a 'speed' channel in m/s or a constant speed (speed_m_s, --speed)",)
    assert _req("gundog", rec, two, speed_m_s=1.0).ok
    assert _req("fit-tracks", rec, two, speed_m_s=1.0).missing == (
        "a magnetometer channel (for the compass heading)",)
    assert _req("straight-line", rec, two).ok


def test_without_gyroscope():
    rec = _recording("accelerometer", "magnetometer")
    five = _fixes(5)
    assert _req("parallel-double", rec, five) == Requirements()
    assert _req("free-double", rec, five).missing == ("a gyroscope channel",)
    assert _req("free-strapdown", rec, five).missing == ("a gyroscope channel",)
    assert _req("smoother", rec, five).missing == ("a gyroscope channel",)
    assert _req("free-heading", rec, five).missing == ("a gyroscope channel (for the attitude)",)
    assert _req("parallel-heading", rec, five) == Requirements()  # the compass
    bare = _recording()
    assert _req("parallel-heading", bare, five).missing == (
        "a magnetometer or a gyroscope channel (for the heading), or a given heading",)
    assert _req("parallel-double", bare, five).missing == ("an accelerometer channel",)


def test_one_fix():
    rec, one = _recording("accelerometer", "gyroscope", "magnetometer"), _fixes(1)
    assert _req("smoother", rec, one) == Requirements()
    assert _req("straight-line", rec, one).ok
    assert _req("parallel-heading", rec, one).missing == (
        "fixes with both x and y at 2 or more distinct times (1 given: 0 s)",)
    assert _req("parallel-double", rec, one).missing == (
        "fixes at 3 or more distinct times on x, y, z (1 given: 0 s)",)
    no_position = Fixes(np.array([1.0]), np.full((1, 3), np.nan))
    assert _req("smoother", rec, no_position).missing == ("a fix with a position (0 given)",)
    assert _req("straight-line", rec, no_position).missing == ("a fix with a coordinate",)
    table = explain(rec, one)
    assert table.splitlines()[0].startswith("parallel-double: needs fixes at 3 or more distinct times")
    assert "smoother: can run" in table and len(table.splitlines()) == len(METHODS)


def test_a_named_method_fails_with_its_requirements_before_fitting():
    rec = _recording("accelerometer", "magnetometer")
    with pytest.raises(navinterp.NavinterpError, match=r"^free-double needs a gyroscope channel$"):
        interpolate(rec, _fixes(5), "free-double")
    assert METHODS["parallel-double"].options_type == (Options,)


def test_run_free_strapdown_on_two_fixes_fails_with_the_sentence(tmp_path, capsys):
    fx = tmp_path / "fixes.csv"
    fx.write_text("t[s],x[m],y[m],z[m],sigma[m]\n0.5,0,0,0,0.1\n30,1,1,0,0.1\n")
    assert run(["run", str(EXAMPLE), "--fixes", str(fx), "--method", "free-strapdown", "-o",
                str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err == ("navinterp: error: free-strapdown needs fixes at 4 or more distinct times on x, y, z (2 given: "
                   "0.5 s, 30 s) — 4, not 3, as the recording does not start at rest: its start velocity is unknown "
                   "too\n")


def test_auto_names_the_candidates_it_skips():
    ds = navinterp.read(EXAMPLE)
    fixes = ds.fixes.select(ds.fixes.t >= ds.recording.t[0]).select(slice(0, None, 2))
    fixes.position = fixes.position.copy()
    fixes.position[:, 2] = np.nan  # heights at the ends only: 2 times on z
    fixes.position[[0, -1], 2] = 0.0
    sol = interpolate(ds.recording, fixes, "auto")
    note = sol.notes[0]
    assert note.startswith("method auto chose")
    assert "; parallel-double skipped (needs fixes at 4 or more distinct times on z (2 given: " in note
    assert "; free-double skipped (needs fixes at 4 or more distinct times on z" in note
    assert "parallel-double" not in note.split(": ", 1)[1].split(";")[0]  # not in the score table
