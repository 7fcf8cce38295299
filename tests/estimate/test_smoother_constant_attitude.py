"""The smoother on a board that does not turn (`constant_attitude`): the simulated thesis board on a
level trolley pushed 20 m east and pulled back, read back from its board log. Its analogue gyros
(0.05 °/s/√Hz, ADC steps of 0.9 °/s, biases of 1–3 °/s) integrated tilt the attitude and leak
gravity into the horizontal; held, the attitude leaves the path to the accelerometer and the fixes."""

from __future__ import annotations

import re

import numpy as np
import pytest
from simulated import max_horizontal_error, read_back, read_back_fixed_every

from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate


def _trolley_line(seed: int):
    return read_back("trolley-line", seed)


@pytest.mark.parametrize("seed", [0, 3])
def test_a_board_that_does_not_turn_is_held(seed):
    """Fixes at 0 s, 20 s (the far end) and the end: held (auto), with the parallel board's start and
    end rests, the max horizontal error is below 0.2 m (5 seeds: 0.016–0.13 m; parallel-double
    0.063 m median); the gyro integrated instead, it is tens of metres (26 m before the constant
    attitude existed). The gyro bias reported is the samples' mean, near the simulated board's
    turn-on bias."""
    res, rec, fixes = _trolley_line(seed)
    # the simulated field's declination, as a user gives their site's (the start heading is the
    # magnetometer's: two fixes on one line do not tell it)
    declination = res.scenario.magnetometer.earth.declination_deg
    held = interpolate(rec, fixes, "smoother", declination_deg=declination)
    free = interpolate(rec, fixes, "smoother", constant_attitude=False, declination_deg=declination)
    e_held, e_free = max_horizontal_error(held, res), max_horizontal_error(free, res)
    print(f"max error held {e_held:.3f} m, gyro integrated {e_free:.3f} m")
    assert any(n.startswith("constant attitude") for n in held.notes)
    assert not any(n.startswith("constant attitude") for n in free.notes)
    assert any(n.startswith("zero velocity over the first and last second") for n in held.notes)
    assert e_held < 0.2, e_held
    assert e_free > 5.0, e_free
    truth = np.asarray(res.scenario.gyroscope.bias)
    for i, ax in enumerate("xyz"):
        assert abs(held.parameters[f"gyro_bias_{ax}"].value - truth[i]) < 0.002


def test_a_turning_board_is_not_held_unless_asked():
    """The thesis walk turns round at 10 m: auto integrates its gyro; the option is checked."""
    _, rec, fixes = read_back("thesis-walk", 0)
    sol = interpolate(rec, fixes, "smoother")
    assert not any(n.startswith("constant attitude") for n in sol.notes)
    with pytest.raises(NavinterpError, match="constant_attitude"):
        interpolate(rec, fixes, "smoother", constant_attitude="yes")
    with pytest.raises(NavinterpError, match="attitude_wobble"):
        interpolate(rec, fixes, "smoother", attitude_wobble=0.0)


def test_the_thesis_boards_magnetometer_gives_the_heading():
    """The thesis board's magnetometer is read as counts less the zero levels its description
    states (the hard iron): auto takes its heading. Two laps of a circle with a fix every 30 s:
    with it the max horizontal error is below 3 m (5 seeds: 2.1–2.4 m), without it (the gyro's
    1 °/s bias uncertainty turning the heading between fixes) about 9 m."""
    res, rec, fixes = read_back_fixed_every("circle", 0, 30.0)
    sc = res.scenario
    assert rec.metadata["magnetometer_hard_iron_corrected"]
    declination = sc.magnetometer.earth.declination_deg
    on = interpolate(rec, fixes, "smoother", declination_deg=declination)
    off = interpolate(rec, fixes, "smoother", declination_deg=declination, magnetometer="off")
    assert any(n.startswith("magnetometer heading updates") for n in on.notes)
    e_on, e_off = max_horizontal_error(on, res), max_horizontal_error(off, res)
    print(f"max error with the magnetometer {e_on:.2f} m, without {e_off:.2f} m")
    assert e_on < 3.0, e_on
    assert e_off > 5.0, e_off


def test_a_walker_turning_round_on_the_spot_is_standing():
    """The stairs (thesis board): three floors, the walker standing and turning round on every
    landing (38 % of the samples at zero speed). Found from the accelerometer alone, the landings
    are rests (about 35 % of the samples, where the gyro test found 11 %) and, with a fix every
    30 s, the max horizontal error is below 0.2 m (5 seeds: 0.04–0.08 m; 0.39 m with the rests
    the gyro test allowed, 2.9 m before the magnetometer was taken)."""
    res, rec, fixes = read_back_fixed_every("stairs", 0, 30.0)
    sc = res.scenario
    sol = interpolate(rec, fixes, "smoother", declination_deg=sc.magnetometer.earth.declination_deg)
    note = next(n for n in sol.notes if n.startswith("zero velocity at rests"))
    share = float(re.search(r"(\d+)% of the samples", note).group(1))
    assert share > 30.0, note
    e = max_horizontal_error(sol, res)
    print(f"stairs: rests {share:.0f} % of the samples, max error {e:.3f} m")
    assert e < 0.2, e
