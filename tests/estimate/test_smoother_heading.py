"""The smoother's initial heading from its hypotheses (12, 30° apart, scored by the fixes): told also
when the two that fit best straddle the truth, rather than left to a disturbed magnetometer."""

from __future__ import annotations

from simulated import max_horizontal_error, read_back

from navinterp.estimate.methods import interpolate


def test_hypotheses_either_side_of_the_truth_tell_the_heading():
    # the car preset, seed 16 (1 Hz GNSS, true heading 0°): 30° and 330° fit within 2.5 of each other,
    # 0° just below; the magnetometer's first half second reads 46°, from which the fixes of the first
    # 30 s were gated off as outliers and the path ran 119 m from the truth
    res, rec, fixes = read_back("car", 16, "gnss.csv")
    sol = interpolate(rec, fixes, "smoother", declination_deg=res.scenario.magnetometer.earth.declination_deg)
    why = next(n for n in sol.notes if n.startswith("initial heading"))
    assert "hypotheses" in why and "magnetometer" not in why, why
    assert max_horizontal_error(sol, res) < 6.0  # the other 19 seeds: 1.3–4.6 m
