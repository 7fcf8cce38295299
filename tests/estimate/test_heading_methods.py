"""Single integration + heading (parallel and free-moving board) on simulated truth with known
heading offset and speed scale, and on the real ms-indoor walks (error at withheld waypoints)."""

from __future__ import annotations

import numpy as np
import pytest
from ms_indoor import median_withheld, split
from scipy.spatial.transform import Rotation
from simulated import max_horizontal_error

import navinterp
from navinterp.estimate.baselines import BaselineOptions, DeadReckoningLinear, RotateScale, StraightLine
from navinterp.estimate.fix_checks import TooFewFixesError
from navinterp.estimate.heading_integration import (
    FreeHeadingIntegration,
    HeadingIntegration,
    HeadingOptions,
    step_activity,
)
from navinterp.model import Channel, Fixes, Recording
from navinterp.sim import presets
from navinterp.sim.fixes import gnss_fixes

OFFSET = 0.3  # rad: the given heading is the truth minus this, so the method must recover +0.3
SCALE = 1.1  # the speed channel reads 1.1 × the true speed: the recovered scale must be 1/1.1

# GNSS-like fixes every 3 s (0.3 m) with an outage for the presets that have only start and end
FIX_PLAN = {"trolley": (3.0, 0.3, [(20.0, 35.0)]), "circle": (3.0, 0.3, [(20.0, 32.0)]), "rectangle": None}


def simulated(name: str, seed: int = 0):
    r = presets.run(presets.scenario(name), seed)
    rng = np.random.default_rng(seed + 100)
    plan = FIX_PLAN[name]
    if plan is None:  # the preset's own 1 Hz GNSS (2.5 m) with its 40-70 s outage
        fixes = next(f for n, f, _ in r.fixes if n == "gnss")
    else:
        fixes, _ = gnss_fixes(r.scenario.trajectory, rng, period=plan[0], sigma=plan[1], outages=plan[2],
                              t1=float(r.t[-1]))
    psi_true = np.unwrap(r.truth.euler[:, 0])
    psi = psi_true - OFFSET + 0.02 * rng.standard_normal(len(psi_true))
    speed = SCALE * np.hypot(r.truth.v[:, 0], r.truth.v[:, 1]) + 0.02 * rng.standard_normal(len(r.t))
    rec = Recording(r.t, {"accelerometer": Channel("accelerometer", r.accel, "m/s^2", ("x", "y", "z")),
                          "speed": Channel("speed", speed, "m/s")})
    return r, rec, fixes, psi


# max horizontal error bounds (m) for the speed-channel model, measured 0.31 / 0.14 / 1.06
CHANNEL_BOUND = {"trolley": 0.5, "circle": 0.3, "rectangle": 1.6}


@pytest.mark.parametrize("name", ["trolley", "circle", "rectangle"])
def test_channel_speed_recovers_offset_and_scale(name):
    r, rec, fixes, psi = simulated(name)
    sol = HeadingIntegration(HeadingOptions(speed="channel")).fit(rec, fixes, heading=psi)
    off, sc = sol.parameters["heading_offset"], sol.parameters["speed_scale"]
    assert abs(off.value - OFFSET) < 3 * off.sigma, sol.summary()
    assert abs(sc.value - 1 / SCALE) < 3 * sc.sigma, sol.summary()
    assert off.sigma < 0.02 and sc.sigma < 0.02
    assert off.source == "fixes" and sc.source == "fixes"
    err = max_horizontal_error(sol, r, skip_nan=False)
    assert err < CHANNEL_BOUND[name]
    # it beats every baseline on the same data (worst error), given the same heading and speed
    for base in (StraightLine(), DeadReckoningLinear(), RotateScale()):
        assert err < max_horizontal_error(base.fit(rec, fixes, heading=psi), r, skip_nan=False), base.name
    # residuals are fix − path; chi²/dof near 1 (the fixes' noise explains the misfit)
    assert sol.metadata["chi2"] / sol.metadata["dof"] < 2.0
    assert np.nanmax(np.abs(sol.residuals[:, :2])) < 5 * np.max(fixes.sigma)
    # the reported σ covers the true error for most samples
    cover = np.abs(sol.position[:, :2] - r.truth.p[:, :2]) < 3 * sol.position_sigma[:, :2]
    assert cover.mean() > 0.9


# constant-speed model: the trolley/circle/rectangle slow down at corners and stops; bounds (m)
# above the measured 3.0 / 3.3 / 14.5, which is the honest cost of that model
CONSTANT_BOUND = {"trolley": 3.5, "circle": 3.8, "rectangle": 16.0}


@pytest.mark.parametrize("name", ["trolley", "circle", "rectangle"])
def test_constant_speed(name):
    r, rec, fixes, psi = simulated(name)
    sol = HeadingIntegration(HeadingOptions(speed="constant")).fit(rec, fixes, heading=psi)
    assert abs(sol.parameters["heading_offset"].value - OFFSET) < 0.05
    mean_speed = np.mean(np.hypot(r.truth.v[:, 0], r.truth.v[:, 1]))
    assert abs(sol.parameters["speed"].value - mean_speed) < 0.15 * mean_speed
    assert max_horizontal_error(sol, r, skip_nan=False) < CONSTANT_BOUND[name]


def test_accelerometer_speed_trolley():
    """The level trolley: speed from the along-track accelerometer integrated once (scale, offset
    and start speed unknown); measured max error 0.65 m."""
    r, rec, fixes, psi = simulated("trolley")
    sol = HeadingIntegration(HeadingOptions(speed="accelerometer")).fit(rec, fixes, heading=psi)
    off = sol.parameters["heading_offset"]
    assert abs(off.value - OFFSET) < 3 * off.sigma
    assert {"speed_scale", "offset", "u0", "b"} <= set(sol.parameters)
    assert max_horizontal_error(sol, r, skip_nan=False) < 0.9


def test_current_is_recovered():
    """A constant drift added to the truth (a current): estimated within 3σ."""
    r, rec, fixes, psi = simulated("circle")
    c = np.array([0.2, -0.1])
    drift = np.outer(fixes.t, c)
    moved = Fixes(fixes.t, fixes.position + np.column_stack([drift, np.zeros(len(fixes))]), fixes.sigma)
    sol = HeadingIntegration(HeadingOptions(speed="channel", current=True)).fit(rec, moved, heading=psi)
    for k, a in enumerate("xy"):
        p = sol.parameters[f"current_{a}"]
        assert abs(p.value - c[k]) < 3 * p.sigma
    truth = r.truth.p[:, :2] + np.outer(r.t, c)
    assert np.max(np.hypot(*(sol.position[:, :2] - truth).T)) < 0.35


def test_free_moving_from_attitude():
    """The circle walked with the board in the hand (it rolls and pitches): the heading comes from
    the truth attitude, rotated by −OFFSET about the vertical."""
    r, rec, fixes, _ = simulated("circle")
    q = (Rotation.from_euler("z", -OFFSET) * r.truth.rotation).as_quat(scalar_first=True)
    sol = FreeHeadingIntegration(HeadingOptions(speed="channel")).fit(rec, fixes, attitude=q)
    off = sol.parameters["heading_offset"]
    assert abs(off.value - OFFSET) < 3 * off.sigma
    assert max_horizontal_error(sol, r, skip_nan=False) < 0.3
    with pytest.raises(navinterp.errors.NavinterpError, match="parallel-board"):
        HeadingIntegration().fit(rec, fixes, attitude=q)


def test_too_few_fixes_and_rank():
    _, rec, fixes, psi = simulated("trolley")
    one = fixes.select(slice(0, 1))
    with pytest.raises(TooFewFixesError, match=r"2 or more distinct times.*\(0 s\)"):
        HeadingIntegration().fit(rec, one, heading=psi)
    with pytest.raises(TooFewFixesError, match="3 or more"):
        HeadingIntegration(HeadingOptions(speed="accelerometer")).fit(rec, fixes.select(slice(0, 2)), heading=psi)
    # fixes only while standing still at the start: heading offset and speed are not determined
    still = Fixes(np.array([0.0, 0.5, 1.0]), np.zeros((3, 3)), np.full((3, 3), 0.05))
    with pytest.raises(TooFewFixesError, match=r"(no fix constrains|do not determine) heading_offset"):
        HeadingIntegration().fit(rec, still, heading=psi)


WALK = "site1_F1_5dd9ef979191710006b57086.txt"


# measured median errors at the withheld waypoints (m), heading from the tilt-compensated compass,
# speed = step activity × unknown scale, with a current (walk-long drift): 1.44 and 0.86
@pytest.mark.parametrize(("parity", "bound"), [(0, 1.6), (1, 1.0)])
def test_ms_indoor_withheld_waypoints(datasets, parity, bound):
    r, use, held = split(datasets, WALK, parity, until_end=True)
    opt = HeadingOptions(speed="channel", current=True, forward_axis=1)
    sol = HeadingIntegration(opt).fit(r, use, speed=step_activity(r))
    assert median_withheld(sol, held) < bound
    straight = median_withheld(StraightLine().fit(r, use), held)
    assert median_withheld(sol, held) < straight
    assert np.all(np.isnan(sol.position[:, 2]))  # no heights in the waypoints


def test_ms_indoor_free_rotation_vector(datasets):
    """Free-moving variant with the phone's own rotation vector as attitude (measured 1.47 m)."""
    r, use, held = split(datasets, WALK, 1, until_end=True)
    rv = r["rotation_vector"].data
    q = np.column_stack([np.sqrt(np.clip(1 - np.sum(rv**2, axis=1), 0, None)), rv])
    sol = FreeHeadingIntegration(HeadingOptions(current=True, forward_axis=1)).fit(r, use, attitude=q)
    assert median_withheld(sol, held) < 1.7


def test_baseline_options_pass_through(datasets):
    r, use, held = split(datasets, WALK, 0, until_end=True)
    sol = DeadReckoningLinear(BaselineOptions(forward_axis=1, speed_m_s=1.0)).fit(r, use)
    assert median_withheld(sol, held) < 1.5  # measured 1.24


@pytest.mark.parametrize(("speed", "current"), [("constant", False), ("accelerometer", True)])
def test_blockwise_outputs_match_the_per_sample_jacobian(monkeypatch, speed, current):
    """The path, velocity and σ are computed in blocks from the sums (σ² = J C Jᵀ with J linear in
    the sums); they must equal the model and its Jacobian evaluated at every sample directly, also
    across block edges (blocks of 7 samples here)."""
    import navinterp.estimate.heading_integration as hi

    monkeypatch.setattr(hi, "CHUNK", 7)
    _, rec, fixes, psi = simulated("trolley")
    sol = HeadingIntegration(HeadingOptions(speed=speed, current=current)).fit(rec, fixes, heading=psi)
    t = rec.t
    cols = HeadingIntegration(HeadingOptions(speed=speed))._basis(rec, None)[0]
    B = np.column_stack([np.broadcast_to(c, t.shape) for c in cols])
    cs = np.column_stack([np.cos(psi[:-1]), np.sin(psi[:-1])]) * np.diff(t)[:, None]
    S = np.zeros((B.shape[1], len(t), 2))
    S[:, 1:] = np.cumsum(B[:-1].T[:, :, None] * cs[None], axis=1)
    model = hi._HeadingModel(S, t - t[0], current)
    x = np.array([sol.parameters[n].value for n in sol.parameter_names])
    np.testing.assert_allclose(sol.position[:, :2], model.position(x), rtol=0, atol=1e-9)
    J = model.jacobian(x)
    var = np.einsum("nap,pq,naq->na", J, sol.covariance, J)
    bridge = hi.bridge_variance(t, fixes.t, sol.metadata["path_noise_m2_s"])
    np.testing.assert_allclose(sol.position_sigma[:, :2], np.sqrt(var + bridge[:, None]), rtol=1e-9)
    _, d, th, c = model.split(x)
    u = B @ th
    np.testing.assert_allclose(sol.velocity[:, 0], u * np.cos(psi + d) + c[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sol.velocity[:, 1], u * np.sin(psi + d) + c[1], rtol=0, atol=1e-9)
    assert np.isnan(sol.velocity[:, 2]).all()
