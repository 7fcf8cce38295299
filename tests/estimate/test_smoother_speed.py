"""The smoother told the speed (`speed_m_s`): the simulated thesis board on a trolley once round a
20 × 8 m corridor loop at about 1 m/s, read back from its board log, with fixes at the start and the
end only (the same place). Its strapdown alone drifts hundreds of metres in the minute; the stated
speed along the forward axis, with the trolley's wheels (`vehicle="on"`: no sideways or vertical
velocity), leaves the heading to the gyro and the magnetometer and the distance to the speed."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from simulated import max_horizontal_error, read_back

import navinterp
from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets


def _trolley(seed: int):
    return read_back("trolley", seed)


def test_a_stated_speed_and_wheels_bring_the_loop_to_metres():
    """Seed 0, told 1.2 m/s (what the dead-reckoning baselines are given; the trolley's median is
    1.0 m/s) and vehicle="on": 3.5 m max horizontal error (fit-tracks 4.95 m); without the speed,
    1444 m. The speed rows apply between the start and end rests, which get zero velocity."""
    res, rec, fixes = _trolley(0)
    told = interpolate(rec, fixes, "smoother", declination_deg=3.0, speed_m_s=1.2, vehicle="on")
    assert told.metadata["speed_updates"] > 500
    assert max_horizontal_error(told, res) < 4.5
    alone = interpolate(rec, fixes, "smoother", declination_deg=3.0, vehicle="on")
    assert alone.metadata["speed_updates"] == 0
    assert max_horizontal_error(alone, res) > 20.0


def test_the_forward_axis_keeps_the_stated_direction():
    """Seed 2 told the trolley's own 1.0 m/s: the first pass (its thesis-board strapdown) drifted
    backwards, and its direction of travel turned the vehicle's forward axis round (body −x), against
    which the speed rows then fought: 41 m. The speed is stated along the body's +x half, so the axes
    are turned back: 3.4 m."""
    res, rec, fixes = _trolley(2)
    sol = interpolate(rec, fixes, "smoother", declination_deg=3.0, speed_m_s=1.0, vehicle="on")
    assert sol.metadata["vehicle_axes"][0][0] > 0.9
    assert max_horizontal_error(sol, res) < 4.5


@pytest.mark.parametrize("options, match", [({"speed_m_s": -1.0}, "speed_m_s must be finite and > 0"),
                                             ({"speed_m_s": 1.0, "speed_sigma_m_s": 0.0},
                                              "speed_sigma_m_s must be finite and > 0")])
def test_a_bad_speed_is_refused(options, match):
    _res, rec, fixes = _trolley(1)
    with pytest.raises(NavinterpError, match=match):
        interpolate(rec, fixes, "smoother", **options)


def test_the_cli_speed_reaches_the_smoother(tmp_path, capsys):
    """`navinterp run … --method smoother --speed 1.2`: the smoother's notes state the speed rows,
    and the written path is the API's (same options, same path to < 1 mm)."""
    from navinterp.cli import run

    res = presets.run(presets.scenario("trolley"), seed=0)
    presets.write(res, tmp_path)
    out = tmp_path / "out"
    assert run(["run", str(tmp_path / "board.log"), "--rate", f"{res.scenario.rate_hz:g}", "--fixes",
                str(tmp_path / "fixes.csv"), "--method", "smoother", "--speed", "1.2", "--declination", "3",
                "-o", str(out)]) == 0
    assert "stated speed 1.2 ± 0.3 m/s along the forward axis" in capsys.readouterr().out
    rec = navinterp.read(tmp_path / "board.log", rate=res.scenario.rate_hz).recording
    fixes = navinterp.read_fixes(tmp_path / "fixes.csv")
    api = interpolate(rec, fixes, "smoother", declination_deg=3.0, speed_m_s=1.2)
    assert api.metadata["speed_updates"] > 500
    with open(out / "path.csv") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    ix = [i for i, h in enumerate(rows[0]) if h.startswith(("x[", "y["))]
    written = np.array([[float(r[i]) for i in ix] for r in rows[1:]])
    assert np.allclose(written, api.position[:, :2], atol=1e-3)
