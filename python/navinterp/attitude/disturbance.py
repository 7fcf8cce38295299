"""Magnetic disturbance detection (the thesis's 4.5.6; DIGEST error 6): a field distorted by a
steel door, a radiator or a magnet on the board must be detected, not trusted.

Three independent tests per sample, all vectorised:
- **heading rate** (`RATE`): the field rotated into ENU with a gyro-only attitude (tilt from gravity,
  heading from the integrated gyro, see `orient(..., use_magnetometer=False)`) keeps a constant
  horizontal direction φ while the field is the Earth's. φ's rate over a centred window of
  `window_s` — the magnetometer's heading rate minus the gyro's — must stay below
  `rate_tol_deg_s` + `rate_rel_tol`·(the board's rotation rate over the window): a small residual
  gyro z offset drifts φ slowly, and residual hard/soft iron and the tilt error (amplified by
  tan(dip)) make φ wobble in proportion to how fast the board turns;
- **field norm** (`NORM`): |m| against the expected intensity (given, or the recording's median),
  relative tolerance `norm_tol`;
- **dip** (`DIP`): the angle between the field and the estimated horizontal plane against the
  expected inclination (given, or the median), tolerance `dip_tol_deg`.
A sample is flagged where the tests tripped on most of a centred `persist_s` window (isolated
noise spikes do not count); the mask is then widened by `margin_s` on each side (a disturbance
fades in before any test trips).
Units of the field are free (µT or hard-iron-corrected counts) when the expected norm is the median.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from .tilt import _rows3, to_rotation

RATE, NORM, DIP = 1, 2, 4
REASONS = {RATE: "heading rate (magnetometer vs gyro)", NORM: "field norm", DIP: "dip angle"}


@dataclass
class MagneticDisturbance:
    """`mask` (N, bool): magnetometer not to be trusted; `reason` (N, uint8): bit set of RATE,
    NORM, DIP of the tests that tripped (before widening: a widened sample has reason 0);
    `rate_difference_deg_s` the magnetometer-minus-gyro heading rate, `norm` the field norm (input
    unit), `dip_deg` the dip (° below horizontal), and the expected values used."""

    t: np.ndarray
    mask: np.ndarray
    reason: np.ndarray
    rate_difference_deg_s: np.ndarray
    norm: np.ndarray
    dip_deg: np.ndarray
    expected_norm: float
    expected_dip_deg: float

    @property
    def fraction(self) -> float:
        """The share of samples flagged as disturbed (0..1)."""
        return float(self.mask.mean()) if self.mask.size else 0.0

    def intervals(self) -> list[tuple[float, float, str]]:
        """(t_start, t_end, reasons) of every flagged stretch."""
        m = self.mask.astype(np.int8)
        d = np.diff(np.concatenate([[0], m, [0]]))
        starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        out = []
        for s, e in zip(starts, ends, strict=True):
            bits = int(np.bitwise_or.reduce(self.reason[s:e]))
            why = ", ".join(v for k, v in REASONS.items() if bits & k) or "margin"
            out.append((float(self.t[s]), float(self.t[e - 1]), why))
        return out


def _centred_rate(t: np.ndarray, x: np.ndarray, window_s: float) -> np.ndarray:
    """(x(t + w/2) − x(t − w/2)) / (their time difference), clipped at the record's ends."""
    n = len(t)
    lo = np.clip(np.searchsorted(t, t - window_s / 2), 0, n - 1)
    hi = np.clip(np.searchsorted(t, t + window_s / 2, side="right") - 1, 0, n - 1)
    dt = t[hi] - t[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(dt > 0, (x[hi] - x[lo]) / dt, 0.0)


def _widen(mask: np.ndarray, t: np.ndarray, margin_s: float) -> np.ndarray:
    if margin_s <= 0 or not mask.any():
        return mask.copy()
    c = np.concatenate([[0], np.cumsum(mask)])
    lo = np.searchsorted(t, t - margin_s)
    hi = np.searchsorted(t, t + margin_s, side="right")
    return (c[hi] - c[lo]) > 0


def detect_magnetic_disturbance(t, mag, q_gyro, *, expected_norm: float | None = None,
                                expected_dip_deg: float | None = None, window_s: float = 1.0,
                                rate_tol_deg_s: float = 6.0, rate_rel_tol: float = 0.1, norm_tol: float = 0.05,
                                dip_tol_deg: float = 4.0,
                                persist_s: float = 0.5, margin_s: float = 0.5) -> MagneticDisturbance:
    """Flag samples where the magnetometer disagrees with the gyro or with the expected field.

    `mag` (N, 3) body frame; `q_gyro` (N, 4) body → ENU from a filter that did **not** use the
    magnetometer (tilt from gravity, heading from the gyro); `t` (N, s).
    """
    t = np.asarray(t, dtype=np.float64)
    m = _rows3(mag, "magnetometer")
    q = np.asarray(q_gyro, dtype=np.float64)
    if len(m) != len(t) or q.shape != (len(t), 4):
        raise NavinterpError(f"t ({len(t)}), mag {m.shape} and q_gyro {q.shape} must have N samples")
    m_n = to_rotation(q).apply(m)  # field in the gyro's ENU frame
    norm = np.linalg.norm(m, axis=1)
    dip = np.degrees(np.arctan2(-m_n[:, 2], np.hypot(m_n[:, 0], m_n[:, 1])))
    phi = np.unwrap(np.arctan2(m_n[:, 1], m_n[:, 0]))
    rate = np.degrees(_centred_rate(t, phi, window_s))
    n = len(t)
    lo = np.clip(np.searchsorted(t, t - window_s / 2), 0, n - 1)
    hi = np.clip(np.searchsorted(t, t + window_s / 2, side="right") - 1, 0, n - 1)
    turned = _angle_between(q[lo], q[hi])  # rad over the window (< π assumed)
    with np.errstate(invalid="ignore", divide="ignore"):
        spin = np.degrees(np.where(hi > lo, turned / (t[hi] - t[lo]), 0.0))
    b0 = float(np.median(norm)) if expected_norm is None else float(expected_norm)
    d0 = float(np.median(dip)) if expected_dip_deg is None else float(expected_dip_deg)
    reason = np.zeros(len(t), dtype=np.uint8)
    reason |= np.where(np.abs(rate) > rate_tol_deg_s + rate_rel_tol * spin, RATE, 0).astype(np.uint8)
    reason |= np.where(np.abs(norm - b0) > norm_tol * b0, NORM, 0).astype(np.uint8)
    reason |= np.where(np.abs(dip - d0) > dip_tol_deg, DIP, 0).astype(np.uint8)
    # persistence: a sample counts when most of the centred window tripped (isolated noise spikes
    # do not), then the mask is widened by the margin
    c = np.concatenate([[0], np.cumsum(reason > 0)])
    lo = np.searchsorted(t, t - persist_s / 2)
    hi = np.searchsorted(t, t + persist_s / 2, side="right")
    steady = (c[hi] - c[lo]) > 0.5 * (hi - lo)
    mask = _widen(steady, t, margin_s)
    return MagneticDisturbance(t, mask, reason, rate, norm, dip, b0, d0)


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation angle (rad) from unit quaternions a to b (N × 4 each, w x y z): 2·atan2(‖v‖, |w|)
    of conj(a) ⊗ b, its vector part v = a_w·b_v − b_w·a_v − a_v × b_v written out (accurate for
    small angles, unlike an arccos of the dot product; 6× faster than scipy's Rotation products)."""
    w = np.abs(np.sum(a * b, axis=1))
    v = a[:, :1] * b[:, 1:] - b[:, :1] * a[:, 1:] - np.cross(a[:, 1:], b[:, 1:])
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=1), w)
