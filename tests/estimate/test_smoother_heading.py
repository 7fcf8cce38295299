"""The smoother on the car preset's seed 16 (1 Hz GNSS, true heading 0°, its magnetometer's field
offset by about 45°): the initial heading told by its hypotheses although the two that fit best
straddle the truth, and the field's rows dropped where they fight the fixes."""

from __future__ import annotations

from simulated import max_horizontal_error, read_back

from navinterp.estimate.methods import interpolate


def test_hypotheses_either_side_of_the_truth_tell_the_heading_and_an_offset_field_is_dropped():
    # 30° and 330° fit within 2.5 of each other, 0° just below: the rule "beats every hypothesis
    # beyond its neighbours by 3" left the heading to the field's first half second (46°); and the
    # field's rows then gated off 44 of the 61 fixes: 119 m from the truth
    res, rec, fixes = read_back("car", 16, "gnss.csv")
    sol = interpolate(rec, fixes, "smoother", declination_deg=res.scenario.magnetometer.earth.declination_deg)
    why = next(n for n in sol.notes if n.startswith("initial heading"))
    assert "hypotheses" in why and "magnetometer" not in why, why
    assert any(n.startswith("magnetometer heading updates not applied: with them") for n in sol.notes), sol.notes
    assert max_horizontal_error(sol, res) < 6.0  # measured 3.07 m; the other 19 seeds: 1.3–4.6 m
    kept = interpolate(rec, fixes, "smoother", declination_deg=3.0, magnetometer="on")
    assert max_horizontal_error(kept, res) > 50.0  # "on" keeps the rows: the failure this guards against
