"""Attitude stage against the simulator's truth and the BROAD optical reference: tilt/TRIAD, the
gyro-aided filter (attitude and gyro offsets), heading from known headings, disturbance detection."""

from __future__ import annotations

import numpy as np
import pytest

import navinterp
from navinterp.attitude import FilterOptions, attitude_filter, orient
from navinterp.attitude.disturbance import detect_magnetic_disturbance
from navinterp.attitude.known_heading import (
    correct_heading,
    headings_between_fixes,
    offset_from_heading_changes,
    remove_offset,
)
from navinterp.attitude.realtime import RealtimeOptions, realtime_attitude
from navinterp.attitude.tilt import attitude_errors, static_gyro_offset, tilt_quaternion, triad, yaw
from navinterp.errors import NavinterpError
from navinterp.model import Channel, Recording
from navinterp.sim import presets
from navinterp.sim.magnetic import DipolePatch, MagnetometerModel

ZURICH = FilterOptions(declination_deg=3.0)  # the simulator's Earth field: 3° E


def _mems_recording(res) -> Recording:
    ax = ("x", "y", "z")
    return Recording(res.t, {"accelerometer": Channel("accelerometer", res.accel, "m/s^2", ax),
                             "gyroscope": Channel("gyroscope", res.gyro, "rad/s", ax),
                             "magnetometer": Channel("magnetometer", res.mag, "uT", ax)})


def _sim(name, tmp_path_factory, scenario=None):
    sc = scenario or presets.scenario(name)
    res = presets.run(sc, seed=0)
    if sc.board == "thesis":  # through the board log: quantized counts, read back as SI / counts
        out = tmp_path_factory.mktemp(name)
        presets.write(res, out)
        return res, navinterp.read(out / "board.log", rate=sc.rate_hz).recording
    return res, _mems_recording(res)


@pytest.fixture(scope="module")
def thesis(tmp_path_factory):
    return _sim("thesis-walk", tmp_path_factory)


@pytest.fixture(scope="module")
def mems(tmp_path_factory):
    return _sim("thesis-walk-mems", tmp_path_factory)


def _true_bias(res):
    p = res.bias_parts["gyroscope"]
    return np.asarray(res.scenario.gyroscope.bias) + p["random_walk_bias"] + p["gauss_markov_bias"]


# --- tilt and TRIAD ---------------------------------------------------------------------------

def test_triad_and_tilt_are_exact_on_error_free_vectors(mems):
    res, _ = mems
    sc = res.scenario
    field = sc.magnetometer.true_field_body(res.t, res.truth.rotation, res.truth.p)
    q = triad(res.truth.f_b[:300], field[:300], declination_deg=3.0)  # the first 3 s: at rest
    e = attitude_errors(q, res.truth.q[:300])
    assert np.nanmax(e.total) < 1e-8
    qt = tilt_quaternion(res.truth.f_b[:300], yaw=yaw(res.truth.q[:300]))
    assert np.nanmax(attitude_errors(qt, res.truth.q[:300]).total) < 1e-8
    # without the declination the heading is off by exactly 3° (magnetic, not true, north)
    e0 = attitude_errors(triad(res.truth.f_b[:10], field[:10]), res.truth.q[:10])
    np.testing.assert_allclose(e0.heading, 3.0, atol=1e-8)
    np.testing.assert_allclose(e0.tilt, 0.0, atol=1e-8)


def test_triad_at_rest_reproduces_the_attitude_within_the_sensor_errors(mems, thesis):
    for res, rec, tilt_max, heading_max in ((*mems, 1.6, 3.0), (*thesis, 2.5, 5.0)):
        n = int(2.5 * res.scenario.rate_hz)
        a, m = rec["accelerometer"].data[:n].mean(0), rec["magnetometer"].data[:n].mean(0)
        e = attitude_errors(triad(a, m, 3.0), res.truth.q[n // 2:n // 2 + 1])
        # the floor is the uncalibrated accelerometer bias (MEMS (0.02, 0.015) g: 1.4°) and its coupling into
        # the heading through the 63.5° dip
        assert e.tilt[0] < tilt_max and abs(e.heading[0]) < heading_max, (e.tilt, e.heading)
        assert e.tilt[0] > 0.2  # the sensor errors are really there


def test_triad_rejects_a_field_along_gravity():
    with pytest.raises(NavinterpError, match="parallel"):
        triad([[0, 0, 9.8]], [[0, 0, -40.0]])


def test_static_offset_removes_the_slow_hand_tilt(mems, thesis):
    for (res, rec), tol in ((mems, 1.0e-3), (thesis, 2.0e-3)):
        t, w, a = rec.t, rec["gyroscope"].data, rec["accelerometer"].data
        b = _true_bias(res)
        plain = static_gyro_offset(t, w, seconds=3.0)
        fixed = static_gyro_offset(t, w, a, seconds=3.0)
        truth = b[:plain.n].mean(0)
        assert np.all(np.abs(fixed.offset - truth) < tol), (fixed.offset, truth)
        # the plain mean is off by the hand's tilt rate (≈ 0.003–0.005 rad/s on x and y)
        assert np.abs(plain.offset - truth)[:2].max() > 2.5e-3
        assert np.all(fixed.standard_error > 0) and np.all(fixed.standard_error < 1e-3)


# --- the filter -------------------------------------------------------------------------------

@pytest.mark.parametrize("which, tilt_rms, tilt_max, hdg_rms, hdg_max", [
    ("mems", 1.5, 2.5, 2.5, 4.0),  # measured 1.22 / 1.90 / 2.05 / 3.18
    ("thesis", 2.2, 3.5, 4.0, 7.0),  # measured 1.78 / 2.9 / 3.49 / 6.14
])
def test_filter_attitude_against_truth(which, tilt_rms, tilt_max, hdg_rms, hdg_max, request):
    res, rec = request.getfixturevalue(which)
    est = orient(rec, options=ZURICH)
    s = attitude_errors(est.q, res.truth.q).summary()
    assert s["tilt_rms_deg"] < tilt_rms and s["tilt_max_deg"] < tilt_max, s
    assert s["heading_rms_deg"] < hdg_rms and s["heading_max_deg"] < hdg_max, s
    assert est.q.shape == (len(rec), 4) and est.bias.shape == (len(rec), 3)
    # without the magnetometer: heading relative to the start (the walk starts facing east, yaw 0)
    nomag = orient(rec, use_magnetometer=False, realtime=False)
    s2 = attitude_errors(nomag.q, res.truth.q).summary()
    assert s2["tilt_rms_deg"] < tilt_rms and s2["heading_max_deg"] < (1.0 if which == "mems" else 4.0), s2


def test_gyro_offsets_converge_without_a_static_start(thesis):
    """No static estimate: the offsets start at 0 and the filter (faster gains) must find the
    thesis board's (0.03, −0.05, 0.02) rad/s; x and y from gravity, z from the magnetometer."""
    res, rec = thesis
    fast = FilterOptions(kp_acc=0.5, kp_mag=0.5, ki_acc=0.05, ki_mag=0.05, declination_deg=3.0)
    est = orient(rec, options=fast, static_offset=False)
    b = _true_bias(res)
    late = rec.t > 30.0
    err = np.abs(est.bias[late] - b[late]).mean(axis=0)
    assert np.all(err < 0.006), err
    assert np.abs(est.bias[0]).max() == 0.0


def test_filter_errors_are_value_errors():
    t = np.arange(5) * 0.01
    z = np.zeros((5, 3))
    with pytest.raises(ValueError, match="not strictly increasing"):
        attitude_filter(t[::-1].copy(), z, z + np.array([0, 0, 9.8]))
    with pytest.raises(ValueError, match="accel has 4 values, expected 5"):
        attitude_filter(t, z, z[:4] + np.array([0, 0, 9.8]), q0=[1, 0, 0, 0])


# --- heading from known headings (thesis 4.5.5) ------------------------------------------------

def test_known_headings_correct_the_drift_and_give_the_z_offset(mems):
    res, rec = mems
    drifting = orient(rec, use_magnetometer=False, static_offset=False,
                      options=FilterOptions(ki_acc=0.0, ki_mag=0.0))
    before = attitude_errors(drifting.q, res.truth.q).summary()
    assert before["heading_max_deg"] > 10.0  # 0.4 °/s z offset over 38 s
    kt = np.array([1.0, 16.0, 37.0])
    ky = np.interp(kt, res.t, np.unwrap(yaw(res.truth.q)))
    bz = _true_bias(res)[:, 2].mean()
    for mode, tol_deg in (("offset", 2.0), ("piecewise", 2.0)):
        c = correct_heading(drifting.t, drifting.q, kt, ky, mode=mode)
        after = attitude_errors(c.q, res.truth.q).summary()
        assert after["heading_rms_deg"] < tol_deg, (mode, after)
        assert np.all(np.abs(c.offset_up - bz) < 1e-3), (mode, c.offset_up, bz)
        assert after["tilt_rms_deg"] == pytest.approx(before["tilt_rms_deg"], abs=1e-9)
    # known heading *changes*: the 180° turn between standing at 2 s and walking back at 25 s
    b, _ = offset_from_heading_changes(drifting.t, drifting.q, [2.0], [25.0], [np.pi])
    assert b == pytest.approx(bz, abs=1e-3)
    fixed = attitude_errors(remove_offset(drifting.t, drifting.q, b), res.truth.q).summary()
    assert fixed["heading_max_deg"] < 4.0
    # directions between the fixes: out east (yaw 0), back west (yaw ±π)
    tm, dirs = headings_between_fixes(res.fixes[0][1])
    np.testing.assert_allclose(tm, [8.0, 0.5 * (16.0 + res.t[-1])])
    assert abs(dirs[0]) < 1e-6 and abs(abs(dirs[1]) - np.pi) < 1e-6


# --- magnetic disturbances (thesis 4.5.6) -------------------------------------------------------

def test_attached_magnet_is_flagged_and_ignored(tmp_path_factory):
    res, rec = _sim("free-path", tmp_path_factory)
    est = orient(rec, options=ZURICH)
    d = est.disturbance
    on = (res.t > 20.5) & (res.t < 24.5)
    off = (res.t < 19.0) | (res.t > 26.0)
    assert d.mask[on].all()
    assert d.mask[off].mean() < 0.01
    assert "field norm" in d.intervals()[0][2]
    blind = orient(rec, options=ZURICH, detect_disturbances=False)
    e_on = attitude_errors(est.q, res.truth.q).summary()
    e_off = attitude_errors(blind.q, res.truth.q).summary()
    assert e_on["heading_max_deg"] < 5.0 < e_off["heading_max_deg"] - 3.0, (e_on, e_off)


def test_steel_door_passage_is_flagged(tmp_path_factory):
    """The preset's door (5, 1, 1) m stays ≥ 1.4 m from the figure-eight: ≤ 0.3 µT, nothing to
    detect (and nothing is flagged). Moved to 0.86 m from the path it gives ~6 µT: flagged."""
    res, rec = _sim("figure-eight", tmp_path_factory)
    assert orient(rec, options=ZURICH).disturbance.fraction == 0.0
    sc = presets.scenario("figure-eight")
    door = DipolePatch("steel door", position=(4.7, 4.0, 0.5), moment=(0.0, 15.0, -10.0))
    sc.magnetometer = MagnetometerModel(patches=(door,))
    res, rec = _sim("figure-eight-door", tmp_path_factory, sc)
    d = orient(rec, options=ZURICH).disturbance
    dev = np.linalg.norm(door.field_enu(res.truth.p), axis=1)
    assert d.mask[dev > 1.0].mean() > 0.6
    assert d.mask[dev < 0.3].mean() == 0.0


@pytest.mark.parametrize("name", ["thesis-walk", "thesis-walk-mems", "circle", "trolley"])
def test_few_false_alarms_on_undisturbed_presets(name, tmp_path_factory):
    _, rec = _sim(name, tmp_path_factory)
    assert orient(rec, options=ZURICH).disturbance.fraction < 0.01


def test_detector_rate_test_catches_a_rotating_field():
    """A level board at rest whose field turns at 20 °/s while the gyro reads 0: RATE trips."""
    n = 1000
    t = np.arange(n) * 0.01
    ang = np.radians(20.0) * np.clip(t - 4.0, 0, 2.0)
    mag = np.column_stack([20 * np.sin(ang), 20 * np.cos(ang), -40 * np.ones(n)])
    d = detect_magnetic_disturbance(t, mag, np.tile([1.0, 0, 0, 0], (n, 1)))
    assert d.mask[(t > 4.3) & (t < 5.7)].all() and not d.mask[t < 3.0].any() and not d.mask[t > 7.0].any()
    assert np.all(d.reason[(t > 4.6) & (t < 5.4)] & 1)


# --- BROAD (real IMU, optical reference) ---------------------------------------------------------

BROAD_TILT = {"02_undisturbed_slow_rotation_B": 0.8, "05_undisturbed_slow_rotation_with_breaks_B": 0.6,
              "11_undisturbed_slow_translation_B": 1.2}  # measured RMS 0.54, 0.36, 0.86°


@pytest.fixture(scope="module")
def broad(datasets):
    out = {}
    for name in [*BROAD_TILT, "30_disturbed_stationary_magnet_C", "32_disturbed_attached_magnet_1cm"]:
        ds = navinterp.read(datasets / "broad" / f"{name}.hdf5")
        out[name] = (ds, orient(ds.recording, realtime=False))
    return out


def test_broad_tilt_on_undisturbed_trials(broad):
    for name, limit in BROAD_TILT.items():
        ds, est = broad[name]
        s = attitude_errors(est.q, ds.reference.quaternion, remove_heading_offset=True).summary()
        assert s["tilt_rms_deg"] < limit, (name, s)
        assert s["tilt_max_deg"] < 3.0, (name, s)


def test_broad_disturbed_trials_are_flagged_far_more(broad):
    clean = max(broad[n][1].disturbance.fraction for n in BROAD_TILT)
    assert clean < 0.02
    for n in ("30_disturbed_stationary_magnet_C", "32_disturbed_attached_magnet_1cm"):
        assert broad[n][1].disturbance.fraction > 0.3 > 10 * clean, n


# --- the free/double estimator with this attitude -----------------------------------------------

def test_free_double_integration_with_filter_attitude(thesis, mems):
    """Regression bound: max position error with the filter's attitude (measured 27.3 m thesis,
    15.0 m MEMS; with the true attitude 0.32 m and 0.06 m). The limit is the time-varying tilt
    error (~1°): g·sin(δθ(t)) ≈ 0.17 m/s² of unmodelled horizontal acceleration, double integrated."""
    from navinterp.estimate.double_integration import DoubleIntegration

    for (res, rec), bound in ((thesis, 35.0), (mems, 20.0)):
        fx = res.fixes[0][1]
        q = orient(rec, options=ZURICH).q
        sol = DoubleIntegration("free-double").fit(rec, fx, attitude=q)
        err = np.linalg.norm(sol.position - res.truth.p, axis=1).max()
        true_att = DoubleIntegration("free-double").fit(rec, fx, attitude=res.truth.q)
        err_true = np.linalg.norm(true_att.position - res.truth.p, axis=1).max()
        assert err_true < 0.6 and err_true < err < bound, (err, err_true)


# --- the real-time (causal) filter ---------------------------------------------------------------

REALTIME_ZURICH = RealtimeOptions(declination_deg=3.0)


def test_realtime_is_causal(mems):
    """Each output sample depends on the samples up to it only: the filter run on the first half
    of the recording gives exactly the first half of the full run."""
    _, rec = mems
    t, w, a, m = rec.t, rec["gyroscope"].data, rec["accelerometer"].data, rec["magnetometer"].data
    full = realtime_attitude(t, w, a, m, options=REALTIME_ZURICH)
    h = len(t) // 2
    half = realtime_attitude(t[:h], w[:h], a[:h], m[:h], options=REALTIME_ZURICH)
    # the filter coefficients come from the mean interval: equal here (uniform sampling)
    np.testing.assert_allclose(half.q, full.q[:h], atol=1e-9)
    np.testing.assert_allclose(half.bias, full.bias[:h], atol=1e-12)


@pytest.mark.parametrize("which, tilt_rms, hdg_max_nomag, bias_tol", [
    ("mems", 2.0, 1.6, 1e-3),  # measured 1.56 / 1.25 (complementary filter, static start: 1.22 / 3.2)
    ("thesis", 2.6, 4.0, 2e-3),  # the thesis board's counts are coarser
])
def test_realtime_attitude_against_truth(which, tilt_rms, hdg_max_nomag, bias_tol, request):
    """The simulated hand-held walk: the real-time filter, starting from the first sample with no
    offset, learns the offset at the initial rest (the turn integrated before rest was detected is
    undone), so that without magnetometer the heading holds to ~1° over 38 s."""
    res, rec = request.getfixturevalue(which)
    est = orient(rec, realtime_options=REALTIME_ZURICH)
    assert est.rest is not None and est.rest[: int(0.5 / np.diff(rec.t).mean())].sum() == 0
    s = attitude_errors(est.q, res.truth.q).summary()
    assert s["tilt_rms_deg"] < tilt_rms, s
    nomag = orient(rec, use_magnetometer=False, realtime_options=REALTIME_ZURICH)
    s2 = attitude_errors(nomag.q, res.truth.q).summary()
    assert s2["tilt_rms_deg"] < tilt_rms and s2["heading_max_deg"] < hdg_max_nomag, s2
    # the offset kept from the initial rest (its last 0.5 s, maybe the motion's start, left out):
    # within 1–2 mrad/s of the simulated one on x and y
    k = int(np.flatnonzero(est.rest[:-1] & ~est.rest[1:])[0]) + 1
    assert np.abs(est.bias[k] - _true_bias(res)[k])[:2].max() < bias_tol, (est.bias[k], _true_bias(res)[k])


def _broad_total_rmse(ds, q):
    ref = ds.reference.quaternion / np.linalg.norm(ds.reference.quaternion, axis=1)[:, None]
    angle = 2 * np.arccos(np.clip(np.abs(np.sum(q * ref, axis=1)), 0, 1))
    mv = ds.recording["movement"].data > 0.5
    return float(np.degrees(np.sqrt(np.nanmean(angle[mv] ** 2))))


@pytest.mark.parametrize("name, new_max, old_min", [
    # fast translation: the accelerometer trusted sample by sample tilts the old filter (20°)
    ("16_undisturbed_fast_translation_B", 1.2, 10.0),
    # a magnet 1 cm from the sensor: the field moves with the board and is rejected on line
    ("32_disturbed_attached_magnet_1cm", 2.6, 2.8),
])
def test_realtime_on_broad_beats_the_complementary_filter(datasets, name, new_max, old_min):
    """BROAD's metric (RMS over the movement samples of the angle of q_est ⊗ q_opt⁻¹, no
    alignment); measured 0.80° / 2.01° for the real-time filter, 20.0° / 3.0° for the old one."""
    ds = navinterp.read(datasets / "broad" / f"{name}.hdf5")
    new = _broad_total_rmse(ds, orient(ds.recording).q)
    old = _broad_total_rmse(ds, orient(ds.recording, realtime=False).q)
    assert new < new_max < old_min < old, (new, old)


def test_realtime_options_are_checked():
    t = np.arange(5) * 0.01
    z = np.zeros((5, 3))
    a = np.tile([0.0, 0.0, 9.81], (5, 1))
    with pytest.raises(ValueError, match="tau_acc"):
        realtime_attitude(t, z, a, options=RealtimeOptions(tau_acc=0.0))


def test_offline_uses_the_recordings_rate_timing(datasets):
    """BROAD's reader declares each gyro sample the mean over the interval it ends; the smoother
    shifts the rates half a sample for its trapezoid. On the 1400 °/s trial 07 (BROAD's metric):
    measured 1.58° with it, 2.32° without (offline VQF: 1.71°)."""
    from navinterp.attitude.smoother import SmootherOptions

    ds = navinterp.read(datasets / "broad" / "07_undisturbed_fast_rotation_B.hdf5")
    assert ds.recording.metadata["rate_timing"] == "interval-end"
    shifted = _broad_total_rmse(ds, orient(ds.recording, smooth=True).q)
    instant = _broad_total_rmse(ds, orient(ds.recording, smooth=True,
                                           smoother_options=SmootherOptions(rate_timing="instant")).q)
    assert shifted < 1.7 < 2.1 < instant, (shifted, instant)
    with pytest.raises(NavinterpError, match="rate_timing"):
        orient(ds.recording, smooth=True, smoother_options=SmootherOptions(rate_timing="midpoint"))
