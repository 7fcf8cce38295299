"""The per-segment navigation-frame acceleration bias: its position and velocity basis."""

from __future__ import annotations

import numpy as np
import pytest

from navinterp.estimate.segment_bias import AccelerationError, OffsetDrift, SegmentBias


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


@pytest.mark.parametrize("block", [
    SegmentBias(((2.0, 30.0), (35.0, 60.0), (61.0, 99.0)), (0, 1), order=1),
    SegmentBias(((2.0, 30.0), (35.0, 60.0)), (0, 1, 2), order=0),
    SegmentBias(tuple((5.0 * k, 5.0 * k + 4.0) for k in range(12)), (0, 1), order=1),  # many: prefix sums
    OffsetDrift.over(0.0, 100.0, (0, 2)),
    AccelerationError.between_knots(np.array([0.0, 20.0, 50.0, 100.0]), (0, 1, 2)),
])
def test_the_path_contribution_equals_the_design_columns(block):
    """add_to's prefix sums (O(N), for a path of 10⁵ samples and dozens of segments) give what the
    design columns give at every sample: before, inside, between and after the segments."""
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 100.0, 3000))
    t[0], t[-1] = 0.0, 100.0
    b = rng.standard_normal(len(block))
    pos, vel = np.zeros((len(t), 3)), np.zeros((len(t), 3))
    block.add_to(t, b, pos, vel)
    for a in range(3):
        axis = np.full(len(t), a)
        want_p = block.columns(t, axis, np.zeros(len(t), bool)) @ b
        want_v = block.columns(t, axis, np.ones(len(t), bool)) @ b
        assert np.allclose(pos[:, a], want_p, rtol=0, atol=1e-12 * max(1.0, np.abs(want_p).max()))
        assert np.allclose(vel[:, a], want_v, rtol=0, atol=1e-12 * max(1.0, np.abs(want_v).max()))
    assert np.abs(pos).max() > 1.0  # the case is not trivial
