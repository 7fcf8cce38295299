"""The per-segment navigation-frame acceleration bias: its position and velocity basis."""

from __future__ import annotations

import numpy as np

from navinterp.estimate.segment_bias import SegmentBias


def test_basis_is_the_double_integral_of_a_unit_step_on_each_segment():
    seg = SegmentBias.between([(0.0, 3.0), (10.0, 12.0), (20.0, 22.0)], order=0)
    assert seg.segments == ((3.0, 10.0), (12.0, 20.0))
    assert seg.names == ["accel_bias_seg0_x", "accel_bias_seg0_y", "accel_bias_seg1_x", "accel_bias_seg1_y"]
    t = np.array([0.0, 5.0, 11.0, 30.0])
    np.testing.assert_allclose(seg.basis(t), [[0, 0], [2, 0], [24.5 + 7, 0], [24.5 + 7 * 20, 32 + 8 * 10]])
    np.testing.assert_allclose(seg.basis(t, velocity=True), [[0, 0], [2, 0], [7, 0], [7, 8]])
    # the position basis is the integral of the velocity basis
    tt = np.linspace(0, 30, 30001)
    v = seg.basis(tt, velocity=True)
    p = np.concatenate([np.zeros((1, 2)), np.cumsum((v[1:] + v[:-1]) / 2 * np.diff(tt)[:, None], axis=0)])
    np.testing.assert_allclose(p, seg.basis(tt), atol=1e-6)
    # columns: each row sees only its own axis, position or velocity as asked
    cols = seg.columns(np.array([11.0, 11.0]), np.array([0, 1]), np.array([False, True]))
    np.testing.assert_allclose(cols, [[31.5, 0, 0, 0], [0, 7, 0, 0]])


def test_the_rate_term_is_the_double_integral_of_a_ramp():
    seg = SegmentBias.between([(0.0, 3.0), (10.0, 12.0)])  # one segment 3..10 s, constant and rate
    assert seg.names == ["accel_bias_seg0_x", "accel_bias_seg0_y", "accel_bias_rate_seg0_x", "accel_bias_rate_seg0_y"]
    assert seg.units == ["m/s^2", "m/s^2", "m/s^3", "m/s^3"]
    np.testing.assert_allclose(seg.prior_sigma(0.34), [0.34, 0.34, 0.34 / 7, 0.34 / 7])
    t = np.array([2.0, 5.0, 12.0])
    np.testing.assert_allclose(seg.basis(t)[:, 1], [0.0, 8 / 6, 343 / 6 + 49 / 2 * 2])
    np.testing.assert_allclose(seg.basis(t, velocity=True)[:, 1], [0.0, 2.0, 24.5])
