"""Sensor error models: noise, random walk, quantization, temperature, magnetic field geometry."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from navinterp.sim.imu import TriadModel, mems_accelerometer
from navinterp.sim.magnetic import AttachedMagnet, DipolePatch, EarthField, MagnetometerModel


def _rng(seed=1):
    return np.random.default_rng(seed)


def test_white_noise_std_is_density_times_root_rate():
    rate, n = 100.0, 200_000
    t = np.arange(n) / rate
    m = TriadModel(noise_density=0.003)
    y, _ = m.measure(np.zeros((n, 3)), t, np.full(n, 25.0), _rng())
    np.testing.assert_allclose(y.std(axis=0), 0.003 * np.sqrt(rate), rtol=0.01)
    np.testing.assert_allclose(y.mean(axis=0), 0.0, atol=4 * 0.03 / np.sqrt(n))


def test_random_walk_variance_grows_linearly_with_time():
    rate, n, k = 50.0, 2000, 400  # 400 independent 40 s runs, one axis each
    t = np.arange(n) / rate
    m = TriadModel(random_walk=0.01)
    ends = [m.measure(np.zeros((n, 3)), t, np.full(n, 25.0), _rng(s))[0] for s in range(k // 3 + 1)]
    at = np.concatenate([e[[499, 1999]] for e in ends], axis=1)  # values at 10 s and 40 s
    var10, var40 = (at ** 2).mean(axis=1)
    assert var10 == pytest.approx(0.01**2 * 9.98, rel=0.2)
    assert var40 == pytest.approx(0.01**2 * 39.98, rel=0.2)


def test_gauss_markov_bias_has_its_std_and_correlation():
    rate, n = 10.0, 400_000
    t = np.arange(n) / rate
    m = TriadModel(bias_instability=0.5, bias_correlation_time=20.0)
    _, parts = m.measure(np.zeros((n, 3)), t, np.full(n, 25.0), _rng())
    gm = parts["gauss_markov_bias"][:, 0]
    assert gm.std() == pytest.approx(0.5, rel=0.05)
    lag = int(20.0 * rate)
    r = np.corrcoef(gm[:-lag], gm[lag:])[0, 1]
    assert r == pytest.approx(np.exp(-1.0), abs=0.05)


def test_bias_scale_misalignment_temperature_saturation_and_quantization():
    m = TriadModel(bias=(0.1, 0.0, -0.2), scale_error=(0.01, 0.0, 0.0), misalignment=(0.002, 0, 0, 0, 0, 0),
                   bias_tc=(0.01, 0.0, 0.0), scale_tc=0.001, t_cal_c=25.0, range=20.0, resolution=0.005)
    x = np.array([[1.0, 2.0, 3.0], [30.0, 0.0, -30.0]])
    y, _ = m.measure(x, np.array([0.0, 1.0]), np.array([35.0, 25.0]), _rng())
    # x axis at 35 °C: (1 + 0.01 + 0.001·10)·(1 + 0.002·2) + 0.1 + 0.01·10, quantized to 5 mm/s²
    want = (1.02 * (1.0 + 0.004) + 0.2)
    assert y[0, 0] == pytest.approx(round(want / 0.005) * 0.005, abs=1e-12)
    assert y[0, 2] == pytest.approx(round((3.0 * 1.01 - 0.2) / 0.005) * 0.005, abs=1e-12)  # scale_tc on all axes
    np.testing.assert_array_equal(y[1, [0, 2]], [20.0, -20.0])  # rails
    steps = np.unique(np.round(np.diff(np.sort(np.unique(y))) / 0.005, 9))
    assert np.all(steps == np.round(steps))  # every value a whole number of steps


def test_mems_defaults_are_quantized_to_one_lsb():
    m = mems_accelerometer()
    n = 5000
    y, _ = m.measure(np.tile([0, 0, 9.80665], (n, 1)), np.arange(n) / 100.0, np.full(n, 25.88), _rng())
    lsb = 32 * 9.80665 / 65536
    np.testing.assert_allclose(y / lsb, np.round(y / lsb), atol=1e-6)
    assert len(np.unique(y[:, 2])) > 3  # noise (70 µg/√Hz → 0.7 mg) spans a few LSB


def test_earth_field_seen_through_the_true_attitude_has_norm_inclination_declination():
    earth = EarthField(total_ut=48.5, inclination_deg=63.5, declination_deg=3.0)
    model = MagnetometerModel(earth=earth, noise_ut=0.0)
    rot = Rotation.random(500, random_state=3)  # body → ENU
    t = np.arange(500) * 0.01
    b_b = model.measure(t, rot, np.zeros((500, 3)), _rng())
    b_n = rot.apply(b_b)  # back into ENU with the true attitude
    np.testing.assert_allclose(np.linalg.norm(b_b, axis=1), 48.5, rtol=1e-12)
    incl = np.degrees(np.arctan2(-b_n[:, 2], np.hypot(b_n[:, 0], b_n[:, 1])))
    decl = np.degrees(np.arctan2(b_n[:, 0], b_n[:, 1]))
    np.testing.assert_allclose(incl, 63.5, atol=1e-9)
    np.testing.assert_allclose(decl, 3.0, atol=1e-9)


def test_hard_soft_iron_magnet_and_patch_are_applied_as_configured():
    w = ((1.1, 0.05, 0.0), (0.05, 0.9, 0.0), (0.0, 0.0, 1.0))
    h = (10.0, -5.0, 2.0)
    plain = MagnetometerModel(noise_ut=0.0)
    iron = MagnetometerModel(noise_ut=0.0, hard_iron_ut=h, soft_iron=w,
                             magnets=(AttachedMagnet(1.0, 2.0, (30.0, 0.0, 0.0)),))
    rot = Rotation.from_euler("ZYX", [[0.3, 0.1, -0.2]] * 3)
    t = np.array([0.0, 1.5, 3.0])
    b0 = plain.measure(t, rot, np.zeros((3, 3)), _rng())
    b1 = iron.measure(t, rot, np.zeros((3, 3)), _rng())
    np.testing.assert_allclose(b1[0], np.asarray(w) @ b0[0] + h, atol=1e-12)
    np.testing.assert_allclose(b1[1], np.asarray(w) @ (b0[1] + [30.0, 0, 0]) + h, atol=1e-12)
    # a 10 A·m² dipole pointing up, 1 m east of it: field −µ0/4π·m/r³ = −1 µT along up
    door = DipolePatch("door", position=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 10.0))
    np.testing.assert_allclose(door.field_enu(np.array([[1.0, 0.0, 0.0]])), [[0.0, 0.0, -1.0]], atol=1e-12)
    np.testing.assert_allclose(door.field_enu(np.array([[0.0, 0.0, 2.0]])), [[0.0, 0.0, 0.25]], atol=1e-12)
