"""The Rust static gyro offset (`navinterp_core::attitude::rest::static_offset`, behind
`static_gyro_offset`) and the per-sample interpolation of the still segments' offsets
(`interpolate_offsets`, behind `still_offsets`) against the numpy formulations they replaced, kept
here as the reference: on BROAD recordings' initial rests and still segments the same offsets,
standard errors and stds, and numpy's `interp` between the knots."""

from __future__ import annotations

import numpy as np
import pytest

import navinterp
from navinterp.attitude.smoother import segments, still_masks, still_offsets
from navinterp.attitude.tilt import rest_at_start, static_gyro_offset


def reference_static_offset(t, w, accel=None):
    """`static_gyro_offset`'s numpy arithmetic before the port: (offset, standard error, std)."""
    n = len(t)
    std = w.std(axis=0, ddof=1)
    offset = w.mean(axis=0)
    var = std**2 / n
    if accel is not None:
        u = accel / np.linalg.norm(accel, axis=1, keepdims=True)
        tc = t - t.mean()
        sxx = float(np.sum(tc**2))
        slope = tc @ (u - u.mean(axis=0)) / sxx  # du/dt, 1/s
        resid = u - u.mean(axis=0) - np.outer(tc, slope)
        slope_var = np.sum(resid**2, axis=0) / max(n - 2, 1) / sxx
        um = u.mean(axis=0)
        ux = np.array([[0.0, -um[2], um[1]], [um[2], 0.0, -um[0]], [-um[1], um[0], 0.0]])
        offset = offset + ux @ slope
        var = var + np.diag(ux @ np.diag(slope_var) @ ux.T)
    return offset, np.sqrt(var), std


@pytest.mark.parametrize("trial", ["02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B",
                                   "30_disturbed_stationary_magnet_C"])
def test_static_offset_equals_the_numpy_reference(datasets, trial):
    rec = navinterp.read(datasets / "broad" / f"{trial}.hdf5").recording
    t, w, a = rec.t, rec["gyroscope"].data, rec["accelerometer"].data
    n = rest_at_start(t, w, a)
    assert n > 1000  # the trials start at rest
    stretches = [(0, n), *[(i, j) for i, j in segments(still_masks(t, w, a)[1]) if j - i >= 10][:5]]
    assert len(stretches) >= 3
    for i, j in stretches:
        for correct_tilt in (True, False):
            got = static_gyro_offset(t[i:j], w[i:j], a[i:j], seconds=np.inf, correct_tilt=correct_tilt)
            off, se, std = reference_static_offset(t[i:j], w[i:j], a[i:j] if correct_tilt else None)
            assert got.n == j - i
            np.testing.assert_allclose(got.offset, off, rtol=0, atol=1e-12)
            np.testing.assert_allclose(got.standard_error, se, rtol=1e-9, atol=1e-15)
            np.testing.assert_allclose(got.std, std, rtol=1e-9, atol=1e-15)
        # the tilt correction (≥ 1e-8 rad/s, 10⁴ × the tolerance) is not zero on these rests: the comparison tests it
        tilted = static_gyro_offset(t[i:j], w[i:j], a[i:j], seconds=np.inf).offset
        assert np.abs(tilted - w[i:j].mean(axis=0)).max() > 1e-8


def test_interpolated_offsets_equal_numpy_interp(datasets):
    rec = navinterp.read(datasets / "broad" / "05_undisturbed_slow_rotation_with_breaks_B.hdf5").recording
    t, w, a = rec.t, rec["gyroscope"].data, rec["accelerometer"].data
    _, still = still_masks(t, w, a)
    bias, knots = still_offsets(t, w, a, still)
    tk = np.array([k[0] for k in knots])
    bk = np.array([k[1] for k in knots])
    assert len(knots) >= 2 and np.ptp(bk, axis=0).max() > 1e-4  # offsets that differ: interpolation matters
    want = np.column_stack([np.interp(t, tk, bk[:, i]) for i in range(3)])
    np.testing.assert_allclose(bias, want, rtol=0, atol=1e-15)
