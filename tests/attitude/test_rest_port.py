"""The Rust initial-rest search and still-segment offsets (`navinterp_core::attitude::rest`,
behind `rest_at_start` and `still_offsets`) against the numpy formulations they replaced, kept
here as the reference: on BROAD recordings (rests at the start, at the end and between motions)
the same rest length, the same segments and the same offsets."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

import navinterp
from navinterp.attitude.smoother import segments, still_masks, still_offsets
from navinterp.attitude.tilt import rest_at_start

from .test_static_offset_port import reference_static_offset


def reference_rest_at_start(t, w, accel, window_s=0.25, gyro_std_max=0.03, accel_std_max=0.2, max_seconds=None):
    a = np.linalg.norm(accel, axis=1)
    end = len(t) if max_seconds is None else int(np.searchsorted(t, t[0] + max_seconds, side="right"))
    edges = np.searchsorted(t, np.arange(t[0], t[end - 1] + window_s, window_s))
    n_rest = 0
    for i0, i1 in pairwise(edges):
        i1 = min(i1, end)
        if i1 - i0 < 3:
            break
        if np.all(w[i0:i1].std(axis=0) < gyro_std_max) and a[i0:i1].std() < accel_std_max:
            n_rest = i1
        else:
            break
    return int(n_rest)


def reference_still_offsets(t, w, a, still, min_still_s=0.3):
    knots = []
    for i, j in segments(still):
        if j - i >= 10 and t[j - 1] - t[i] >= min_still_s:
            # the numpy static offset (static_gyro_offset itself is in Rust since)
            knots.append((0.5 * (t[i] + t[j - 1]), reference_static_offset(t[i:j], w[i:j], a[i:j])[0]))
    return knots


@pytest.mark.parametrize("trial", ["05_undisturbed_slow_rotation_with_breaks_B", "07_undisturbed_fast_rotation_B",
                                   "24_disturbed_tapping_A"])
def test_rust_ports_equal_the_numpy_reference(datasets, trial):
    rec = navinterp.read(datasets / "broad" / f"{trial}.hdf5").recording
    t, w, a = rec.t, rec["gyroscope"].data, rec["accelerometer"].data
    for max_seconds in (None, 5.0):
        want = reference_rest_at_start(t, w, a, max_seconds=max_seconds)
        assert rest_at_start(t, w, a, max_seconds=max_seconds) == want
    assert reference_rest_at_start(t, w, a) > 1000  # the trials start at rest: not a comparison of zeros
    _, still = still_masks(t, w, a)
    bias, knots = still_offsets(t, w, a, still)
    ref = reference_still_offsets(t, w, a, still)
    assert len(knots) == len(ref) >= 2
    for (tm, off), (tm_ref, off_ref) in zip(knots, ref, strict=True):
        assert tm == tm_ref
        np.testing.assert_allclose(off, off_ref, rtol=0, atol=1e-12)
    tk = np.array([k[0] for k in ref])
    bk = np.array([k[1] for k in ref])
    np.testing.assert_allclose(bias, np.column_stack([np.interp(t, tk, bk[:, i]) for i in range(3)]), atol=1e-12)
