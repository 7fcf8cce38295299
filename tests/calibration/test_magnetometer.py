"""Magnetometer: ellipsoid fit recovers simulated hard/soft iron within its standard errors; refuses
poor coverage; real data (BROAD, fur seal) give the expected fields."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from navinterp.calibration import magnetometer as mag
from navinterp.errors import NavinterpError
from navinterp.sim.magnetic import EarthField, MagnetometerModel

from .truth import coverage_2sigma

S_TRUE = np.array([[1.08, 0.04, -0.03], [0.04, 0.95, 0.02], [-0.03, 0.02, 1.01]])
O_TRUE = np.array([12.0, -7.5, 30.0])


def simulate(seed: int, n: int = 1500, noise: float = 0.3, rots: Rotation | None = None):
    rng = np.random.default_rng(seed)
    model = MagnetometerModel(earth=EarthField(48.5, 63.5, 3.0), hard_iron_ut=tuple(O_TRUE),
                              soft_iron=tuple(map(tuple, S_TRUE)), noise_ut=noise)
    rots = Rotation.random(n, random_state=seed) if rots is None else rots
    t = np.arange(len(rots)) / 100.0
    return model.measure(t, rots, np.zeros((len(rots), 3)), rng)


def test_recovers_hard_and_soft_iron_within_reported_errors_over_50_seeds():
    d = np.cbrt(np.linalg.det(S_TRUE))
    W_true, B_true = np.linalg.inv(S_TRUE) * d, 48.5 * d
    errs, ses = [], []
    for seed in range(50):
        c = mag.fit_ellipsoid(simulate(seed), f"sim{seed}")
        iu = np.triu_indices(3)
        errs.append(np.concatenate([c.hard_iron - O_TRUE, (c.soft_iron - W_true)[iu], [c.field_strength - B_true]]))
        ses.append(np.concatenate([c.hard_iron_stderr, c.soft_iron_stderr[iu], [c.field_strength_stderr]]))
        assert np.linalg.det(c.soft_iron) == pytest.approx(1.0, abs=1e-9)
        assert c.residual_rms == pytest.approx(0.3, rel=0.1)  # the simulated noise
    errs, ses = np.array(errs), np.array(ses)
    assert coverage_2sigma(errs, ses) >= 0.85
    assert np.all(ses[:, :3] < 0.05) and np.all(np.abs(errs[:, :3]) < 0.1)  # µT: tight, and really tight


def test_minmax_is_the_hard_iron_only_case():
    t = np.linspace(0, 1, 20000)
    smooth = Rotation.from_euler("zyx", np.column_stack([20 * np.pi * t, 1.4 * np.sin(37 * t), 3.0 * np.sin(23 * t)]))
    m = simulate(1, noise=0.05, rots=smooth)
    hi = mag.hard_iron_minmax(m)
    # with soft iron the extremes are off by the ellipsoid's skew: close, but not the centre
    assert np.all(np.abs(hi.offset - O_TRUE) < 3.0)
    assert hi.stderr == pytest.approx(np.full(3, 0.05 / np.sqrt(2)), rel=0.1)
    sphere_only = MagnetometerModel(hard_iron_ut=tuple(O_TRUE), noise_ut=0.05).measure(
        t, smooth, np.zeros((20000, 3)), np.random.default_rng(2))
    assert np.all(np.abs(mag.hard_iron_minmax(sphere_only).offset - O_TRUE) < 0.3)


def test_planar_rotation_is_refused_with_the_coverage_figures():
    yaw = np.linspace(0, 4 * np.pi, 2000)
    rots = Rotation.from_euler("z", yaw[:, None])  # heading only, board level: a circle, not a sphere
    with pytest.raises(NavinterpError, match=r"planar\.log: the rotation covered \d+% of the sphere.*needs 40%"):
        mag.fit_ellipsoid(simulate(3, rots=rots), "planar.log")


def test_stationary_cloud_is_refused():
    rots = Rotation.from_rotvec(np.full((3000, 3), 0.01) * np.random.default_rng(0).standard_normal((3000, 3)))
    with pytest.raises(NavinterpError, match=r"still\.log: "):
        mag.fit_ellipsoid(simulate(4, rots=rots), "still.log")


def broad_mag(datasets, name):
    h5py = pytest.importorskip("h5py")
    with h5py.File(datasets / "broad" / f"{name}.hdf5") as f:
        return f["imu_mag"][:]


def test_broad_rotation_trials_and_attached_magnet(datasets):
    fits = {n: mag.fit_ellipsoid(broad_mag(datasets, n), n) for n in
            ("02_undisturbed_slow_rotation_B", "05_undisturbed_slow_rotation_with_breaks_B",
             "32_disturbed_attached_magnet_1cm")}
    und = [fits["02_undisturbed_slow_rotation_B"], fits["05_undisturbed_slow_rotation_with_breaks_B"]]
    for c in und:
        # Berlin: about 49.7 µT total (WMM); the fit finds 44.7 µT indoors, hard iron below 1 µT
        assert 43.0 < c.field_strength < 47.0
        assert np.all(np.abs(c.hard_iron) < 1.0)
        assert c.residual_rms < 1.0 and c.coverage > 0.6
        assert np.all(np.abs(np.diag(c.soft_iron) - 1) < 0.03)
    magnet = fits["32_disturbed_attached_magnet_1cm"]
    # the magnet 1 cm away: hard iron about 20 µT off along x, dozens of standard errors
    shift = magnet.hard_iron - und[0].hard_iron
    assert np.linalg.norm(shift) > 15.0
    assert np.linalg.norm(shift) > 50 * np.linalg.norm(magnet.hard_iron_stderr + und[0].hard_iron_stderr)
    assert magnet.residual_rms > 5 * und[0].residual_rms  # and the field is no longer an ellipsoid


def test_broad_translation_trial_without_rotation_is_refused(datasets):
    with pytest.raises(NavinterpError, match=r"11_undisturbed_slow_translation_B: .*(ellipsoid|cover)"):
        mag.fit_ellipsoid(broad_mag(datasets, "11_undisturbed_slow_translation_B"), "11_undisturbed_slow_translation_B")


def test_furseal_raw_magnetometer_becomes_uniform_in_norm(datasets):
    d = np.genfromtxt(datasets / "furseal-trackreconstruction" / "rawdata.csv", delimiter=",", skip_header=1,
                      usecols=(3, 4, 5))
    c = mag.fit_ellipsoid(d, "rawdata.csv")
    norm = np.linalg.norm(c.apply(d), axis=1)
    minmax = np.linalg.norm(d - mag.hard_iron_minmax(d).offset, axis=1)
    cv, cv_minmax = norm.std() / norm.mean(), minmax.std() / minmax.mean()
    assert cv < 0.03  # 2.7 %: the seal's field is uniform within a few percent
    assert cv < 0.65 * cv_minmax  # soft iron matters: hard iron alone leaves 4.7 %
    assert 60 < c.field_strength < 70 and c.coverage > 0.9
