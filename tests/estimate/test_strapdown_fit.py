"""free-strapdown: the attitude-error columns against re-integration, the compass equations, and
the whole fit against simulated truth (circle and thesis walk, MEMS IMU)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from simulated import read_back, read_back_fixed_every

import navinterp
from navinterp import _core
from navinterp.estimate.attitude_errors import AttitudeErrors, Compass
from navinterp.estimate.attitude_errors import rotate as rotate_all
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets


def _sim(name, seed=0, fix_every=None):
    """(scenario, simulation result, recording, fixes) of preset `name` with the MEMS board, the
    fixes its fixes.csv or, with `fix_every`, exact ones every `fix_every` s."""
    sc = presets.scenario(name, board="mems")
    res, rec, fixes = read_back(sc, seed) if fix_every is None else read_back_fixed_every(sc, seed, fix_every)
    return sc, res, rec, fixes


def _integrate(t, w, a, r0, b, M):
    rate = w - b
    corrected = np.ascontiguousarray(rate - rate @ M.T)
    return _core.strapdown(t, corrected, a, r0.as_quat()[[3, 0, 1, 2]].tolist(), [0, 0, 0], [0, 0, 0])


def test_position_columns_match_reintegration():
    """Each column (per unit of initial attitude error, gyro offset, scale, cross-axis term) equals
    the change of the strapdown position when that error is applied and the IMU re-integrated."""
    _, res, rec, _ = _sim("circle")
    t, w = rec.t, rec["gyroscope"].data
    a = np.ascontiguousarray(rec["accelerometer"].data)
    r0 = Rotation.from_quat(res.truth.q[0, [1, 2, 3, 0]])
    b = np.zeros(3)
    q, _, p = _integrate(t, w, a, r0, b, np.zeros((3, 3)))
    C = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    errors = AttitudeErrors(t, C, np.einsum("nij,nj->ni", C, a), w - b)
    times = t[::700]
    cols = np.stack([errors.columns(times, np.full(len(times), ax), np.zeros(len(times), bool)) for ax in range(3)],
                    axis=1)  # (n, 3, p)
    eps = 1e-5
    for k, name in enumerate(errors.names):
        M = np.zeros((3, 3))
        r, bb = r0, b
        if k < 3:
            r = Rotation.from_rotvec(eps * np.eye(3)[k]) * r0
        elif k < 6:
            bb = b + eps * np.eye(3)[k - 3]
        else:
            i, j = errors.gyro_terms[k - 6]
            M[i, j] = eps
        numeric = (_integrate(t, w, a, r, bb, M)[2] - p)[::700] / eps
        scale = np.abs(numeric).max()
        assert scale > 1.0, name  # every error moves this 57 s circle measurably
        assert np.abs(cols[:, :, k] - numeric).max() < 2e-3 * scale, name


def test_the_path_correction_equals_the_design_columns():
    """add_to (ψ(t) for all unknowns in one integral, the wandering offset as a piecewise-linear
    rate through its knots) moves the path at each time by what the kernel's columns say: the two
    are the same trapezoid integrals, computed apart."""
    _, res, rec, _ = _sim("circle")
    t, w = rec.t, rec["gyroscope"].data
    C = Rotation.from_quat(res.truth.q[:, [1, 2, 3, 0]]).as_matrix()
    knots = np.array([t[0], 15.0, 31.0, t[-1]])
    errors = AttitudeErrors(t, C, rotate_all(C, rec["accelerometer"].data), w, offset_knots=knots)
    x = np.random.default_rng(5).normal(0, 1, len(errors.names)) * 1e-3
    pos, vel = np.zeros((len(t), 3)), np.zeros((len(t), 3))
    errors.add_to(t, x, pos, vel)
    k = np.arange(0, len(t), 350)
    for ax in range(3):
        for velocity, got in ((False, pos), (True, vel)):
            want = errors.columns(t[k], np.full(len(k), ax), np.full(len(k), velocity)) @ x
            assert np.abs(want).max() > 1e-3  # the unknowns move this path
            assert np.abs(got[k, ax] - want).max() < 1e-9 * np.abs(want).max()


def test_compass_equations_recover_a_heading_error_and_a_hard_iron():
    """With the true attitude turned by 4° about up and a hard iron added to the field, the compass
    equations alone (initial heading error and hard iron as unknowns) give both back. (The tilt
    needs the fixes: on a level circle the compass alone cannot tell it from the heading.)"""
    sc, res, rec, _ = _sim("circle")
    t = rec.t
    hard = np.array([6.0, -4.0, 3.0])
    turned = Rotation.from_rotvec([0, 0, np.radians(4.0)]) * Rotation.from_quat(res.truth.q[:, [1, 2, 3, 0]])
    C = turned.as_matrix()
    decl = np.radians(sc.magnetometer.earth.declination_deg)
    compass = Compass(res.mag + hard, np.arange(0, len(t), 50), np.zeros(3), np.radians(1.0), decl)
    errors = AttitudeErrors(t, C, np.zeros((len(t), 3)), rec["gyroscope"].data, misalignment=False, compass=compass)
    A, y, s, _ = errors.equations()
    n = len(errors.names)
    use = [2, n - 4, n - 3, n - 2]  # heading, hard iron (the declination correction would duplicate the heading)
    x, *_ = np.linalg.lstsq(A[:, use] / s[:, None], y / s, rcond=None)
    assert np.degrees(x[0]) == pytest.approx(-4.0, abs=0.1)  # ψ_z undoes the turn
    assert np.abs(x[1:] - hard).max() < 0.5  # µT


def test_many_compass_equations_folded_into_their_triangle_solve_alike():
    """A compass at 2 Hz gives thousands of equations on a few unknowns: the system keeps their
    weighted QR triangle instead (factored once, not in every solve). The estimate, its covariance,
    χ² and the degrees of freedom equal those from the equations themselves."""
    from navinterp.estimate.double_integration import DoubleIntegration
    from navinterp.estimate.least_squares import Prior, solve
    from navinterp.estimate.linear_model import Block

    sc, res, rec, fixes = _sim("circle", fix_every=30.0)
    t = rec.t
    C = Rotation.from_quat(res.truth.q[:, [1, 2, 3, 0]]).as_matrix()
    compass = Compass(res.mag, np.arange(0, len(t), 50), np.zeros(3), np.radians(5.0),
                      np.radians(sc.magnetometer.earth.declination_deg))
    errors = AttitudeErrors(t, C, rotate_all(C, rec["accelerometer"].data), rec["gyroscope"].data, compass=compass)
    n = len(errors.names)
    block = Block(errors, np.zeros(n), np.full(n, 0.01))
    di = DoubleIntegration("free-strapdown")
    system = di.system(rec, fixes, res.truth.q, (block,))
    A, y, s, _ = errors.equations()
    assert system.folded == len(y) - (n + 1) > 0
    est = di.solve(system)
    # the same equations unfolded: the other rows, then the compass's in full
    other = len(system.y) - (n + 1)
    H = np.vstack([system.H[:other], np.pad(A, ((0, 0), (system.H.shape[1] - n, 0)))])
    keep = system.keep
    names = [m for m, k in zip(system.names, keep, strict=True) if k]
    ref = solve(H[:, keep], np.concatenate([system.y[:other], y]), np.concatenate([system.s[:other], s]),
                Prior(system.prior.mean[keep], system.prior.sigma[keep]), names)
    sd = np.sqrt(np.diag(ref.covariance))  # alike to rounding, each unknown on the scale of its σ
    assert np.all(np.abs(est.x[keep] - ref.x) < 1e-6 * sd)
    cov = est.covariance[np.ix_(keep, keep)]
    assert np.all(np.abs(cov - ref.covariance) < 1e-6 * np.outer(sd, sd))
    assert est.fit.chi2 == pytest.approx(ref.chi2, rel=1e-9) and est.fit.dof == ref.dof


def test_circle_with_fixes_every_30_s_within_a_metre():
    """MEMS IMU, two laps of a 5 m circle, fixes every 30 s (3 fixes), declination given: the
    filter's attitude gives free-double 4–5 m; the strapdown fit gets under 1 m."""
    sc, res, rec, fixes = _sim("circle", seed=0, fix_every=30.0)
    decl = sc.magnetometer.earth.declination_deg
    sol = interpolate(rec, fixes, "free-strapdown", declination_deg=decl)
    err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
    assert err.max() < 1.0
    base = interpolate(rec, fixes, "free-double")
    assert np.linalg.norm((base.position - res.truth.p)[:, :2], axis=1).max() > 2 * err.max()
    # the gyro offsets the fixes found, against the simulated turn-on offsets
    found = np.array([sol.parameters[f"gyro_offset_{a}"].value for a in "xy"])
    assert np.abs(found - np.array(sc.gyroscope.bias[:2])).max() < 1e-3  # rad/s (0.06 °/s of 0.3–0.5 °/s)
    assert "Levenberg–Marquardt" in " ".join(sol.notes) and "not converged" not in " ".join(sol.notes)
    assert np.all(np.isfinite(sol.position_sigma[:, :2]))


def test_needs_a_gyroscope():
    _, _, rec, fixes = _sim("thesis-walk-mems")
    del rec.channels["gyroscope"]
    with pytest.raises(navinterp.NavinterpError, match="gyroscope"):
        interpolate(rec, fixes, "free-strapdown")


def test_a_wandering_gyro_offset_on_a_five_minute_walk():
    """300 s of circling without rests, fixes every 30 s: the gyro offset's rate random walk
    (0.001 °/s/√s simulated) bends a constant-offset fit (10.1 m measured); piecewise linear
    between knots at the fixes it halves (4.5 m), and a navigation-frame acceleration error
    between the knots — what the model leaves out, the tilt's random walk leaking gravity — takes
    it to 1.5 m: without it the fixes are met by bending the calibration."""
    sc = presets.scenario("circle", board="mems", duration=300.0)
    res, rec, fixes = read_back_fixed_every(sc, 0, 30.0)
    variants = {"constant offset": dict(gyro_offset_walk_rad_s_sqrt_s=0.0, acceleration_error_sigma_m_s2=0.0),
                "wandering offset": dict(acceleration_error_sigma_m_s2=0.0), "default": {}}
    errs, sols = {}, {}
    for name, options in variants.items():
        sols[name] = interpolate(rec, fixes, "free-strapdown", declination_deg=3.0, **options)
        errs[name] = np.linalg.norm((sols[name].position - res.truth.p)[:, :2], axis=1).max()
    assert errs["wandering offset"] < 0.6 * errs["constant offset"]
    assert errs["default"] < 0.5 * errs["wandering offset"] and errs["default"] < 2.0
    names = sols["default"].parameters
    assert sum(n.startswith("accel_error_seg") for n in names) == 3 * 10  # 10 intervals, x y z
    assert not any(n.startswith("accel_error_seg") for n in sols["wandering offset"].parameters)
    # its σ: the fixes' 5 cm at the fixes (never 0 beside them: each point of the one grid it is
    # interpolated on is a positive quadratic form), and the truth within 3 σ everywhere
    sol = sols["default"]
    sigma = sol.position_sigma[:, :2]
    at_fix = np.searchsorted(sol.t, fixes.t).clip(0, len(sol.t) - 1)
    assert sigma.min() > 0.04 and np.all(sigma[at_fix] < 0.051)
    assert np.all(np.abs(sol.position - res.truth.p)[:, :2] < 3 * sigma)


def test_fixes_in_a_local_frame_turned_70_degrees():
    """A floor plan's y axis is not north: the circle with its fixes (and truth) turned 70° about
    up into a local frame, a fix every 10 s. The start heading is searched (8 starts), the compass
    tells only heading changes (its declination is free), and the path fits (0.02 m measured; with
    a fix only every 30 s the circle's heading is barely determined in a local frame)."""
    from dataclasses import replace as dc_replace

    sc, res, rec, fixes = _sim("circle", seed=0, fix_every=10.0)
    turn = Rotation.from_rotvec([0.0, 0.0, np.radians(70.0)])
    local = dc_replace(fixes, position=turn.apply(fixes.position), frame_name="floor plan")
    sol = interpolate(rec, local, "free-strapdown", declination_deg=sc.magnetometer.earth.declination_deg)
    err = np.linalg.norm((sol.position - turn.apply(res.truth.p))[:, :2], axis=1)
    assert err.max() < 0.2
    note = next(n for n in sol.notes if "local frame" in n)
    found = float(note.split("turned by ")[1].split("°")[0])
    assert abs((found - 70.0 + 180.0) % 360.0 - 180.0) <= 22.5  # the nearest of the 45° starts
    assert abs(np.degrees(sol.parameters["declination_correction"].value) + 70.0) < 5.0  # north turned with it


def test_a_fit_that_leaves_its_priors_far_behind_says_so():
    """A 300 s circle with the gyro offset held constant (no wandering offset) cannot be fitted:
    the accelerometer scales run to 0.2–0.8 (prior 1 ± 0.05) and the path is metres off. The
    solution names those parameters in a warning; the default fit (offset wandering) stays
    within its priors."""
    sc = presets.scenario("circle", board="mems", duration=300.0)
    _, rec, fixes = read_back_fixed_every(sc, 0, 30.0)
    decl = sc.magnetometer.earth.declination_deg
    bent = interpolate(rec, fixes, "free-strapdown", declination_deg=decl, gyro_offset_walk_rad_s_sqrt_s=0.0)
    far = bent.metadata["far_from_prior"]
    assert any(name.startswith("scale_") for name in far) and min(far.values()) > 5
    assert any(n.startswith("warning:") and "not to be trusted" in n for n in bent.notes)
    good = interpolate(rec, fixes, "free-strapdown", declination_deg=decl)
    assert "far_from_prior" not in good.metadata


def test_the_gyro_calibration_applied_in_the_integration_equals_correcting_first():
    """strapdown_attitude with a calibration (offset piecewise linear between knots, M) gives the
    attitude of the rates corrected beforehand in numpy, (I − M)(ω_m − b(t)) at the samples and at
    the RK4 midpoints."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.009, 0.011, 3000))
    w = np.column_stack([0.3 * np.sin(1.1 * t), 0.2 * np.cos(0.7 * t), 0.5 + 0.4 * np.sin(2.3 * t)])
    knots = np.array([t[0], 9.0, 21.0, t[-1]])
    offsets = rng.normal(0, 0.01, (4, 3))
    M = rng.normal(0, 0.01, (3, 3))
    w_mid = _core.midpoint_values(t, w)
    t_mid = 0.5 * (t[1:] + t[:-1])

    def corrected(tt, ww):
        r = ww - np.column_stack([np.interp(tt, knots, offsets[:, i]) for i in range(3)])
        return r - r @ M.T

    q0 = [0.9, 0.1, -0.2, 0.3]
    want, C_want = _core.strapdown_attitude(t, np.ascontiguousarray(corrected(t, w)), q0,
                                            midpoints=np.ascontiguousarray(corrected(t_mid, w_mid)))
    got, C = _core.strapdown_attitude(t, w, q0, midpoints=w_mid, offset_knots=knots, offsets=offsets, misalignment=M)
    assert np.abs(got - want).max() < 1e-12
    assert np.abs(C - C_want).max() < 1e-12
    plain, _ = _core.strapdown_attitude(t, w, q0, midpoints=w_mid)
    assert np.abs(plain - want).max() > 1e-2  # the calibration matters at this size
    # the offset-corrected rate alone (what the attitude errors' rate terms take)
    r = _core.gyro_rate_corrected(t, w, knots, offsets)
    assert np.abs(r - (w - np.column_stack([np.interp(t, knots, offsets[:, i]) for i in range(3)]))).max() < 1e-15
    # body to navigation: the rotation matrices applied to vectors
    v = rng.normal(0, 1, (len(t), 3))
    assert np.abs(rotate_all(C, v) - np.matmul(C, v[:, :, None])[:, :, 0]).max() < 1e-15


@pytest.mark.parametrize("kwargs, message", [
    ({"offset_knots": np.array([0.0, 1.0])}, "go together"),
    ({"offset_knots": np.array([0.0, 1.0]), "offsets": np.zeros((3, 3))}, "2 offset knots but 3 offsets"),
    ({"offset_knots": np.array([0.0, 0.0]), "offsets": np.zeros((2, 3))}, "strictly increasing"),
    ({"offset_knots": np.array([0.0]), "offsets": np.full((1, 3), np.nan)}, "offsets not finite"),
    ({"misalignment": np.zeros((2, 3))}, "3×3"),
])
def test_a_bad_gyro_calibration_is_an_error_that_says_what(kwargs, message):
    t = np.arange(10) * 0.01
    with pytest.raises(ValueError, match=message):
        _core.strapdown_attitude(t, np.zeros((10, 3)), [1.0, 0.0, 0.0, 0.0], **kwargs)


def test_folded_rows_keep_every_misfit_of_a_staircase():
    """fold_rows turns 3000 equations whose later columns start late (a wandering offset's
    changes, zero before their knots) into at most p + 1 rows with the same misfit for every x,
    factored chunk by chunk as the columns come in."""
    from navinterp.estimate.least_squares import fold_rows

    rng = np.random.default_rng(11)
    m, p = 3000, 60
    A = rng.normal(size=(m, p))
    starts = np.concatenate([np.zeros(12, int), np.sort(rng.integers(0, m, p - 13)), [m]])  # the last column unused
    A[np.arange(m)[:, None] < starts[None, :]] = 0.0
    y = rng.normal(size=m)
    T, t = fold_rows(A, y)
    assert T.shape[1] == p and len(T) <= p + 1 and np.all(T[:, -1] == 0)
    for x in rng.normal(size=(5, p)):
        assert np.sum((T @ x - t) ** 2) == pytest.approx(np.sum((A @ x - y) ** 2), rel=1e-11)
    # the least-squares solution itself, against numpy's on the equations
    x_ref = np.linalg.lstsq(A[:, :-1], y, rcond=None)[0]
    x = np.linalg.lstsq(T[:, :-1], t, rcond=None)[0]
    assert np.abs(x - x_ref).max() < 1e-10 * np.abs(x_ref).max()
