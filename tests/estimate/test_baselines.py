"""The biologging baselines: straight line, dead reckoning with linear misfit correction
(tagtools fit_tracks), per-segment rotate-and-scale (Gundog.Tracks)."""

from __future__ import annotations

import numpy as np
import pytest
from ms_indoor import median_withheld, split

import navinterp
from navinterp.estimate.baselines import (
    BaselineOptions,
    DeadReckoningLinear,
    RotateScale,
    StraightLine,
    bridge_variance,
    dead_reckon,
    heading_from_attitude,
    speed_scale,
    unwrap,
)
from navinterp.estimate.fix_checks import TooFewFixesError
from navinterp.model import Channel, Fixes, Recording
from navinterp.sim import presets


@pytest.fixture(scope="module")
def circle():
    r = presets.run(presets.scenario("circle"), 0)
    fix_t = np.arange(0.0, r.t[-1], 5.0)
    p = r.scenario.trajectory.state(fix_t).p
    fixes = Fixes(fix_t, p, np.full(p.shape, 0.05))
    return r, fixes


def _rec(r, speed):
    return Recording(r.t, {"speed": Channel("speed", speed, "m/s")})


def test_straight_line_through_fixes_and_sigma(circle):
    r, fixes = circle
    sol = StraightLine(BaselineOptions(assumed_speed_m_s=1.5)).fit(_rec(r, np.ones(len(r.t))), fixes)
    # residuals are the sample path interpolated at the fix times (between samples at 74 Hz: mm)
    assert np.nanmax(np.abs(sol.residuals)) < 5e-3
    mid = 0.5 * (fixes.t[3] + fixes.t[4])
    expect = 0.5 * (fixes.position[3] + fixes.position[4])
    assert np.allclose(sol.position_at([mid])[0], expect, atol=0.02)
    i = np.searchsorted(r.t, mid)
    assert sol.position_sigma[i, 0] == pytest.approx(np.hypot(0.05 / np.sqrt(2), 1.5 * 5 / 4), rel=0.02)
    assert sol.position_sigma[np.searchsorted(r.t, fixes.t[3]), 0] == pytest.approx(0.05, rel=0.05)
    # constant after the last fix, σ growing
    assert np.allclose(sol.position[-1], fixes.position[-1])
    assert sol.position_sigma[-1, 0] > sol.position_sigma[np.searchsorted(r.t, fixes.t[-1]), 0]
    # the chord cuts the circle: 5 s at 1.2 m/s on a 5 m radius leaves a sagitta ~ 0.9 m
    err = np.hypot(*(sol.position[:, :2] - r.truth.p[:, :2]).T)
    assert 0.5 < err.max() < 1.5


def _car(outage=(100.0, 130.0)):
    """A car at 10 m/s round a 100 m radius (1 m/s² lateral) for 200 s, IMU-free recording at 50 Hz,
    RTK-like fixes every 0.25 s (1 cm) with an outage."""
    t = np.arange(0.0, 200.0, 0.02)
    th = t / 10.0
    p = np.column_stack([100 * np.sin(th), 100 * (1 - np.cos(th)), np.zeros(len(t))])
    ft = np.arange(0.0, 200.0, 0.25)
    ft = ft[(ft <= outage[0]) | (ft >= outage[1])]
    fth = ft / 10.0
    fp = np.column_stack([100 * np.sin(fth), 100 * (1 - np.cos(fth)), np.zeros(len(ft))])
    return Recording(t, {}), Fixes(ft, fp, np.full(fp.shape, 0.01)), p


def test_straight_line_takes_a_cars_top_speed_from_its_fixes():
    """The chord across a 30 s outage of a car at 10 m/s cuts the arc by up to 93 m: a walker's
    assumed 1.4 m/s bounds it at 21 m (2σ) and leaves the truth beyond 3σ on most of the outage;
    the speed the fixes' chords show (|v_x|, |v_y| up to 10 m/s, their 90th percentile 9.9) covers it."""
    rec, fixes, truth = _car()
    gap = (rec.t > 100.0) & (rec.t < 130.0)
    sol = StraightLine().fit(rec, fixes)
    v = sol.metadata["top_speed_m_s"]
    assert v["x"] == pytest.approx(10 * np.sin(0.9 * np.pi / 2), rel=0.02)
    assert v["y"] == pytest.approx(10 * np.sin(0.9 * np.pi / 2), rel=0.02)
    assert v["z"] == 1.4  # nothing moves vertically: the floor
    z = np.abs(sol.position - truth)[gap, :2] / sol.position_sigma[gap, :2]
    assert np.mean(z <= 3) == 1.0 and np.max(z) < 2.0  # the bound is 2σ
    walker = StraightLine(BaselineOptions(assumed_speed_m_s=1.4)).fit(rec, fixes)
    zw = np.abs(walker.position - truth)[gap, :2] / walker.position_sigma[gap, :2]
    assert np.mean(zw <= 3) < 0.6
    # between the dense fixes (0.25 s) the 1 g bound is the tighter: e = (t−a)(b−t)/(b−a)·A(b−a)/2
    i = np.searchsorted(rec.t, 50.125)
    w = (rec.t[i] - 50.0) / 0.25
    exc = w * (1 - w) * 0.25 * 9.81 * 0.25 / 2
    fix = 0.01 * np.hypot(w, 1 - w)
    assert sol.position_sigma[i, 0] == pytest.approx(np.hypot(fix, exc / 2), rel=1e-6)


def test_speed_scale_never_below_a_walkers_and_blind_to_the_fixes_noise():
    """Sparse fixes of a walk (a chord per 30 s at 1 m/s) and a loop's start and end fix show less
    than a walker's top speed: the floor stays. Fixes of a stationary receiver with 2.5 m noise at
    1 Hz: the chords span 25 s (√2·2.5 / 0.14 m/s), so the noise does not read as speed."""
    ft = np.arange(0.0, 301.0, 30.0)
    assert speed_scale(ft, 1.0 * ft, np.full(len(ft), 0.05)) == 1.4
    assert speed_scale(np.array([0.0, 60.0]), np.zeros(2), np.full(2, 0.05)) == 1.4
    rng = np.random.default_rng(3)
    ft = np.arange(0.0, 600.0, 1.0)
    assert speed_scale(ft, 2.5 * rng.standard_normal(len(ft)), np.full(len(ft), 2.5)) == 1.4
    # without the span the same noise reads as ~7 m/s (|Δ| of two 2.5 m errors per second, 90th percentile)
    d = np.abs(np.diff(2.5 * rng.standard_normal(len(ft))))
    assert np.quantile(d, 0.9) > 5.0
    # a car's 1 Hz GNSS of 2.5 m at 14 m/s along x: its speed, the noise a few per cent
    x = 14.0 * ft + 2.5 * rng.standard_normal(len(ft))
    assert speed_scale(ft, x, np.full(len(ft), 2.5)) == pytest.approx(14.0, rel=0.03)


def test_rotate_scale_undoes_a_constant_rotation_and_scale(circle):
    """Dead reckoning with the truth heading off by 0.4 rad and the speed 20 % too high: every
    segment's similarity undoes both, so the path is the truth up to the DR's own discretisation."""
    r, fixes = circle
    psi = np.unwrap(np.arctan2(r.truth.v[:, 1], r.truth.v[:, 0])) + 0.4
    speed = 1.2 * np.hypot(r.truth.v[:, 0], r.truth.v[:, 1])
    rec = _rec(r, speed)
    sol = RotateScale().fit(rec, fixes, heading=psi)
    inside = r.t <= fixes.t[-1]
    err = np.hypot(*(sol.position[inside, :2] - r.truth.p[inside, :2]).T)
    assert err.max() < 0.03
    assert np.nanmax(np.abs(sol.residuals[:, :2])) < 5e-3
    # linear correction passes through the fixes but keeps the rotated shape in between
    lin = DeadReckoningLinear().fit(rec, fixes, heading=psi)
    assert np.nanmax(np.abs(lin.residuals[:, :2])) < 5e-3
    err_lin = np.hypot(*(lin.position[inside, :2] - r.truth.p[inside, :2]).T)
    assert err_lin.max() > 10 * err.max()
    assert err_lin.max() < 1.5
    # z from the fixes (linear)
    assert np.all(np.isfinite(sol.position[:, 2]))


def test_dead_reckoning_linear_removes_a_constant_drift(circle):
    """A constant velocity error (a current) is linear in time: the linear correction removes it."""
    r, fixes = circle
    psi = np.unwrap(np.arctan2(r.truth.v[:, 1], r.truth.v[:, 0]))
    speed = np.hypot(r.truth.v[:, 0], r.truth.v[:, 1])
    drift = np.array([0.3, -0.2])
    moved = Fixes(fixes.t, fixes.position + np.column_stack([np.outer(fixes.t, drift), np.zeros(len(fixes))]),
                  fixes.sigma)
    sol = DeadReckoningLinear().fit(_rec(r, speed), moved, heading=psi)
    truth = r.truth.p[:, :2] + np.outer(r.t, drift)
    inside = r.t <= fixes.t[-1]
    assert np.max(np.hypot(*(sol.position[inside, :2] - truth[inside]).T)) < 0.03
    # after the last fix: dead reckoning forward without the drift, σ growing
    assert sol.position_sigma[-1, 0] > sol.position_sigma[np.searchsorted(r.t, fixes.t[-2]), 0]


def test_dead_reckon_and_attitude_heading():
    t = np.linspace(0, 10, 1001)
    d = dead_reckon(t, np.full(len(t), 2.0), np.full(len(t), np.pi / 2))
    assert np.allclose(d[-1], [0.0, 20.0], atol=1e-9)
    yaw = np.linspace(0, 4 * np.pi, 50)
    q = np.column_stack([np.cos(yaw / 2), np.zeros(50), np.zeros(50), np.sin(yaw / 2)])
    assert np.allclose(heading_from_attitude(q, 0), yaw)
    assert np.allclose(heading_from_attitude(q, 1), yaw + np.pi / 2)


def test_errors(circle):
    r, fixes = circle
    rec = _rec(r, np.ones(len(r.t)))
    with pytest.raises(TooFewFixesError, match=r"2 or more distinct times.*it has 1"):
        RotateScale().fit(rec, fixes.select(slice(0, 1)), heading=np.zeros(len(r.t)))
    with pytest.raises(navinterp.errors.NavinterpError, match="no 'speed' channel and no constant speed"):
        DeadReckoningLinear().fit(Recording(r.t, {}), fixes, heading=np.zeros(len(r.t)))
    late = Fixes(np.array([0.0, r.t[-1] + 5.0]), np.zeros((2, 3)))
    with pytest.raises(navinterp.errors.NavinterpError, match="outside the recording"):
        StraightLine().fit(rec, late)


WALK = "site1_F1_5dd9ef979191710006b57086.txt"


@pytest.mark.parametrize(("parity", "measured"), [(0, 1.91), (1, 2.87)])
def test_ms_indoor_straight_line(datasets, parity, measured):
    """Every other waypoint (of those inside the recording) as fixes, the rest withheld: the
    straight line's median error at the withheld waypoints (the issue quotes about 2.3 m)."""
    r, use, held = split(datasets, WALK, parity, until_end=True)
    sol = StraightLine().fit(r, use)
    med = median_withheld(sol, held)
    assert med == pytest.approx(measured, abs=0.02)
    # the dead-reckoning baselines (compass heading, 1 m/s) beat it on both splits (measured 1.13-1.45)
    o = BaselineOptions(forward_axis=1, speed_m_s=1.0)
    for m in (DeadReckoningLinear(o), RotateScale(o)):
        s = m.fit(r, use)
        e = float(np.median(np.hypot(*(s.position_at(held.t)[:, :2] - held.position[:, :2]).T)))
        assert e < min(med, 1.6), m.name


def test_bridge_variance_gap_by_gap_equals_the_per_sample_formula():
    """q·(t−a)(b−t)/(b−a) between fixes a, b and q·|t − nearest fix| outside, also with a fix on a
    sample, two fixes in one gap of the samples, and fixes outside the samples."""
    t = np.linspace(0.0, 10.0, 1001)
    ft = np.array([-1.0, 0.5, 2.0, 2.004, 2.0055, 7.0, 12.0])
    q = 0.3
    v = bridge_variance(t, ft, q)
    j = np.searchsorted(ft, t, side="right") - 1
    a, b = ft[j], ft[j + 1]
    np.testing.assert_allclose(v, q * (t - a) * (b - t) / (b - a), rtol=1e-12, atol=1e-15)
    ft2 = np.array([1.0, 4.0])
    expected = np.where(t < 1.0, q * (1.0 - t), np.where(t >= 4.0, q * (t - 4.0), q * (t - 1.0) * (4.0 - t) / 3.0))
    np.testing.assert_allclose(bridge_variance(t, ft2, q), expected, rtol=1e-12, atol=1e-15)
    many = np.linspace(-0.5, 10.5, 1500)  # the per-sample path for many fixes gives the same
    j = np.searchsorted(many, t, side="right") - 1
    np.testing.assert_allclose(bridge_variance(t, many, q),
                               q * (t - many[j]) * (many[j + 1] - t) / (many[j + 1] - many[j]), rtol=1e-12)


def test_unwrap_returns_a_continuous_heading_as_it_is():
    psi = np.linspace(0.0, 20.0, 500)
    assert unwrap(psi) is psi
    wrapped = np.angle(np.exp(1j * psi))
    np.testing.assert_allclose(unwrap(wrapped), psi, atol=1e-12)
