"""The bounded per-segment rotate-and-scale (`navinterp.estimate.segment_similarity`, used by gundog
and pdr): an out-and-back segment, where the exact similarity of the old code explodes, stays within
a bound; well-determined segments are still rotated and scaled exactly."""

from __future__ import annotations

import numpy as np

from navinterp.estimate.baselines import RotateScale, dead_reckon
from navinterp.estimate.segment_similarity import DETERMINED, PRIOR, fit_segments
from navinterp.model import Channel, Fixes, Recording

RATE = 50.0


def _walk():
    """Three 20 s segments at 1 m/s: east 20 m; out 10 m north and back 9.5 m (out and back: the
    fixes 0.5 m apart); east 20 m. The dead reckoning's heading is 4° off on the way back (a
    magnetic disturbance or a gyro jump) and its speed 5 % high throughout, on top of a constant
    0.3 rad offset that every segment's rotation should absorb."""
    t = np.arange(0.0, 60.0 + 1 / RATE / 2, 1 / RATE)
    psi = np.zeros(len(t))
    speed = np.ones(len(t))
    back = (t >= 30.0) & (t < 40.0)
    psi[(t >= 20.0) & (t < 30.0)] = np.pi / 2
    psi[back] = -np.pi / 2
    speed[back] = 0.95  # 9.5 m back
    truth = dead_reckon(t, speed, psi)
    measured_psi = psi + 0.3 + np.where(back, np.radians(4.0), 0.0)
    rec = Recording(t, {"speed": Channel("speed", 1.05 * np.ones(len(t)), "m/s")})
    ft = np.array([0.0, 20.0, 40.0, 60.0])
    fp = np.column_stack([np.interp(ft, t, truth[:, 0]), np.interp(ft, t, truth[:, 1]), np.zeros(4)])
    return t, truth, rec, Fixes(ft, fp, np.full(fp.shape, 0.05)), measured_psi


def test_out_and_back_segment_is_bounded():
    t, truth, rec, fixes, psi = _walk()
    sol = RotateScale().fit(rec, fixes, heading=psi)
    err = np.hypot(*(sol.position[:, :2] - truth).T)
    turn = np.searchsorted(t, 30.0)  # the far end of the out-and-back, 10 m from its fixes
    # the old code's exact similarity zF/zD on that segment (its displacement 0.73 m, 3.5 % of the
    # 21 m walked: above its 1 % limit, so it was used): a scale of 0.68 and a rotation of 71°,
    # 12.1 m off at the turn
    d = dead_reckon(t, rec["speed"].data, psi)
    i0, i1 = np.searchsorted(t, [20.0, 40.0])
    zD = complex(*(d[i1] - d[i0]))
    zF = complex(*(fixes.position[2, :2] - fixes.position[1, :2]))
    old = fixes.position[1, 0] + 1j * fixes.position[1, 1] + zF / zD * complex(*(d[turn] - d[i0]))
    old_err = abs(old - complex(*truth[turn]))
    assert old_err > 8.0
    # bounded: the neighbours' rotation and the walker's scale, the misfit spread linearly. The
    # bound: the heading error of the way back (4° over 9.5 m: 0.66 m) plus the 5 % speed error
    # left of 10 m once the median scale is taken (0.3 m) — under 1 m; the fixes are 0.5 m apart
    # (measured: 0.42 m)
    assert err[turn] < 1.0
    assert err[i0:i1].max() < 1.0
    segs = sol.metadata["segments"]
    assert [s["choice"] for s in segs] == [DETERMINED, PRIOR, DETERMINED]
    assert "|D|/L = 0.03 < 0.5 (out and back" in segs[1]["why"]
    assert any("misfit spread linearly" in n and "20.0–40.0 s" in n for n in sol.notes)
    # the determined segments: rotation −0.3 rad and scale 1/1.05 recovered, so they follow the truth
    for k in (0, 2):
        assert abs(segs[k]["rotation_rad"] + 0.3) < 0.01
        assert abs(segs[k]["scale"] - 1 / 1.05) < 0.01
    assert err[:i0].max() < 0.05 and err[i1:].max() < 0.05


def test_perpendicular_segment_takes_the_prior():
    """A segment whose dead-reckoned displacement is at 90° to the chord (on the others: 0°) is not
    believed: it gets its neighbours' rotation, the others their own."""
    zD = np.array([10.0, 10.0, 10.0j, 10.0])
    zF = np.array([10.0, 10.5, 10.0, 9.5])
    fit = fit_segments(zD, zF, np.abs(zD), np.full(4, 0.1))
    assert fit.choice == [DETERMINED, DETERMINED, PRIOR, DETERMINED]
    assert "rotation 90°" in fit.why[2]
    assert abs(np.angle(fit.z[2])) < 1e-9 and abs(abs(fit.z[2]) - 1.0) < 0.03
    # well determined: near its exact 10.5/10, pulled a fifth of the way toward the median scale 1.0
    # (data weight 10²/(0.1² + 0.5²) = 385 against the prior's 1/0.1² = 100)
    assert 1.035 < fit.z[1].real < 1.045 and abs(fit.z[1].imag) < 1e-9


def test_a_drifting_heading_is_followed_by_the_continuous_similarity():
    """A staircase walk (12 m east, 12 m north, … at 1.2 m/s) whose heading drifts 0.5 °/s on top
    of a 0.3 rad offset, speed 5 % high, a fix at every other corner (every 20 s). Between two fixes
    the drift turns the heading by 10°: one rotation per segment is right only at its middle and
    5° off at its ends, so the corner between the fixes misses by 0.78 m (measured). pdr's
    similarity continuous along the path (knots at the fixes, `fit_knots`) follows the drift: 0.11 m
    at the corners (measured), 0.04 m median against 0.49."""
    from navinterp.estimate.pedestrian import PedestrianDeadReckoning

    t = np.arange(0.0, 120.0 + 1 / RATE / 2, 1 / RATE)
    psi = np.where(np.minimum(t // 10.0, 11) % 2 == 0, 0.0, np.pi / 2)
    truth = dead_reckon(t, np.full(len(t), 1.2), psi)
    measured = psi + 0.3 + np.radians(0.5) * t
    speed = np.full(len(t), 1.26)
    rec = Recording(t, {"speed": Channel("speed", speed, "m/s")})
    ft = np.arange(0.0, 120.1, 20.0)
    fp = np.column_stack([np.interp(ft, t, truth[:, 0]), np.interp(ft, t, truth[:, 1]), np.zeros(len(ft))])
    fixes = Fixes(ft, fp, np.full(fp.shape, 0.05))
    corners = np.isin(np.round(t, 3), np.arange(10.0, 120.0, 20.0))
    errors = {}
    for continuous in (True, False):
        method = PedestrianDeadReckoning()
        method.continuous = continuous
        sol = method.fit(rec, fixes, heading=measured, speed=speed)
        errors[continuous] = np.hypot(*(sol.position[:, :2] - truth).T)
        assert ("knots" in sol.metadata) == continuous
    assert errors[False][corners].max() > 0.6
    assert errors[True][corners].max() < 0.15
    assert np.median(errors[True]) < 0.1 < 0.4 < np.median(errors[False])
    # on the fixes the path is still exact
    assert np.all(errors[True][np.isin(np.round(t, 3), ft)] < 1e-6)
