"""Accelerometer multi-position calibration: simulated offsets, scales and misalignment recovered
within the reported errors; orientations that do not excite every axis are refused."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from navinterp.calibration import accelerometer as acc
from navinterp.errors import NavinterpError
from navinterp.sim.imu import G, TriadModel

from .truth import coverage_2sigma, lower_factor, static_orientations, static_segments

MODEL = TriadModel(bias=(0.25, -0.15, 0.35), scale_error=(0.01, -0.008, 0.005),
                   misalignment=(0.004, -0.003, 0.002, 0.004, -0.002, 0.003), noise_density=250e-6 * G)


def truth():
    A = np.linalg.inv(np.diag(1 + np.asarray(MODEL.scale_error)) @ MODEL.matrix())
    return np.asarray(MODEL.bias), lower_factor(A)


@pytest.mark.parametrize("n_orient, misalignment", [(12, True), (8, False)])
def test_recovers_offsets_scales_misalignment_within_reported_errors(n_orient, misalignment):
    b_true, K_true = truth()
    if not misalignment:  # the diagonal model is only right when the axes are orthogonal
        K_true = np.diag(1 / (1 + np.asarray(MODEL.scale_error)))
    model = MODEL if misalignment else TriadModel(bias=MODEL.bias, scale_error=MODEL.scale_error,
                                                  noise_density=MODEL.noise_density)
    errs, ses = [], []
    il = np.tril_indices(3)
    for seed in range(50):
        rng = np.random.default_rng(seed)
        segs = static_segments(model, static_orientations(n_orient, rng), rng)
        c = acc.calibrate(segs)
        assert c.misalignment is misalignment and c.n_orientations == n_orient
        errs.append(np.concatenate([c.offset - b_true, (c.matrix - K_true)[il]]))
        ses.append(np.concatenate([c.offset_stderr, c.matrix_stderr[il]]))
    errs, ses = np.array(errs), np.array(ses)
    keep = ses.mean(axis=0) > 0  # the diagonal model has no off-diagonal parameters
    assert coverage_2sigma(errs[:, keep], ses[:, keep]) >= 0.85
    assert np.all(np.abs(errs[:, :3]) < 0.01)  # m/s²: offsets to about 1 mg


def test_calibrated_norm_is_g():
    rng = np.random.default_rng(3)
    segs = static_segments(MODEL, static_orientations(12, rng), rng)
    c = acc.calibrate(segs)
    f = c.apply(np.array([s.mean for s in segs]))
    assert np.allclose(np.linalg.norm(f, axis=1), G, atol=2e-3)
    raw = np.linalg.norm(np.array([s.mean for s in segs]), axis=1)
    assert np.ptp(raw) > 0.1  # uncalibrated norms scatter by more than 1 %


def test_orientations_not_exciting_all_axes_are_refused():
    rng = np.random.default_rng(0)
    # z up or down only, tilted by at most 20°: x and y never see gravity
    tilts = Rotation.from_euler("xy", rng.uniform(-0.35, 0.35, (12, 2)))
    flips = Rotation.from_euler("x", np.where(np.arange(12) % 2, np.pi, 0.0)[:, None])
    segs = static_segments(MODEL, flips * tilts, rng)
    with pytest.raises(NavinterpError, match=r"do not excite all axes"):
        acc.calibrate(segs)
    with pytest.raises(NavinterpError, match=r"5 static orientations.*needs at least 6"):
        acc.calibrate(static_segments(MODEL, static_orientations(5, rng), rng))


def test_static_segments_found_in_a_recording():
    rate = 100.0
    rng = np.random.default_rng(1)
    rots = static_orientations(3, rng)
    parts = []
    for i in range(3):
        f = rots[i].apply([0, 0, G], inverse=True)
        parts.append(np.tile(f, (500, 1)))  # 5 s at rest
        parts.append(np.tile(f, (200, 1)) + rng.normal(0, 2.0, (200, 3)))  # 2 s handled
    a = np.vstack(parts) + rng.normal(0, 0.02, (2100, 3))
    segs = acc.static_segments(a, rate)
    assert len(segs) == 3
    for s, r in zip(segs, range(3), strict=True):
        assert abs(s.start - 700 * r) <= 100 and (s.stop - s.start) >= 400
        np.testing.assert_allclose(s.mean, rots[r].apply([0, 0, G], inverse=True), atol=0.01)
