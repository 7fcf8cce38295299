"""The Rust magnetic-disturbance detection (`navinterp_core::attitude::disturbance`, behind
`detect_magnetic_disturbance`) against the numpy formulation it replaced, kept here as the
reference: on BROAD recordings with a magnet near the board and without, the same samples are
flagged for the same reasons, with the same rates, norms and dips."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import navinterp
from navinterp.attitude import orient
from navinterp.attitude.disturbance import DIP, NORM, RATE, detect_magnetic_disturbance


def _centred_rate(t, x, window_s):
    n = len(t)
    lo = np.clip(np.searchsorted(t, t - window_s / 2), 0, n - 1)
    hi = np.clip(np.searchsorted(t, t + window_s / 2, side="right") - 1, 0, n - 1)
    dt = t[hi] - t[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(dt > 0, (x[hi] - x[lo]) / dt, 0.0)


def _widen(mask, t, margin_s):
    if margin_s <= 0 or not mask.any():
        return mask.copy()
    c = np.concatenate([[0], np.cumsum(mask)])
    lo = np.searchsorted(t, t - margin_s)
    hi = np.searchsorted(t, t + margin_s, side="right")
    return (c[hi] - c[lo]) > 0


def _angle_between(a, b):
    w = np.abs(np.sum(a * b, axis=1))
    v = a[:, :1] * b[:, 1:] - b[:, :1] * a[:, 1:] - np.cross(a[:, 1:], b[:, 1:])
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=1), w)


def reference(t, m, q, window_s=1.0, rate_tol_deg_s=6.0, rate_rel_tol=0.1, norm_tol=0.05, dip_tol_deg=4.0,
              persist_s=0.5, margin_s=0.5):
    """The numpy detection as it was before the Rust port (defaults, medians as expected values)."""
    m_n = Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply(m)
    norm = np.linalg.norm(m, axis=1)
    dip = np.degrees(np.arctan2(-m_n[:, 2], np.hypot(m_n[:, 0], m_n[:, 1])))
    phi = np.unwrap(np.arctan2(m_n[:, 1], m_n[:, 0]))
    rate = np.degrees(_centred_rate(t, phi, window_s))
    n = len(t)
    lo = np.clip(np.searchsorted(t, t - window_s / 2), 0, n - 1)
    hi = np.clip(np.searchsorted(t, t + window_s / 2, side="right") - 1, 0, n - 1)
    turned = _angle_between(q[lo], q[hi])
    with np.errstate(invalid="ignore", divide="ignore"):
        spin = np.degrees(np.where(hi > lo, turned / (t[hi] - t[lo]), 0.0))
    b0, d0 = float(np.median(norm)), float(np.median(dip))
    reason = np.zeros(n, dtype=np.uint8)
    reason |= np.where(np.abs(rate) > rate_tol_deg_s + rate_rel_tol * spin, RATE, 0).astype(np.uint8)
    reason |= np.where(np.abs(norm - b0) > norm_tol * b0, NORM, 0).astype(np.uint8)
    reason |= np.where(np.abs(dip - d0) > dip_tol_deg, DIP, 0).astype(np.uint8)
    c = np.concatenate([[0], np.cumsum(reason > 0)])
    lo = np.searchsorted(t, t - persist_s / 2)
    hi = np.searchsorted(t, t + persist_s / 2, side="right")
    steady = (c[hi] - c[lo]) > 0.5 * (hi - lo)
    return _widen(steady, t, margin_s), reason, rate, norm, dip, b0, d0


@pytest.mark.parametrize("trial", ["30_disturbed_stationary_magnet_C", "32_disturbed_attached_magnet_1cm",
                                   "02_undisturbed_slow_rotation_B"])
def test_rust_port_equals_the_numpy_reference(datasets, trial):
    rec = navinterp.read(datasets / "broad" / f"{trial}.hdf5").recording
    q = orient(rec, use_magnetometer=False).q  # tilt from gravity, heading from the gyro
    m = rec["magnetometer"].data
    got = detect_magnetic_disturbance(rec.t, m, q)
    mask, reason, rate, norm, dip, b0, d0 = reference(rec.t, m, q)
    if trial.startswith("30") or trial.startswith("32"):
        assert 0.05 < mask.mean() < 0.95  # a real disturbance: the comparison is not of empty masks
    np.testing.assert_array_equal(got.mask, mask)
    np.testing.assert_array_equal(got.reason, reason)
    np.testing.assert_allclose(got.rate_difference_deg_s, rate, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.norm, norm, rtol=1e-14)
    np.testing.assert_allclose(got.dip_deg, dip, rtol=0, atol=1e-9)
    assert got.expected_norm == pytest.approx(b0, rel=1e-14) and got.expected_dip_deg == pytest.approx(d0, abs=1e-9)
