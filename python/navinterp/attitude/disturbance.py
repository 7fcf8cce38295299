"""Magnetic disturbance detection (the thesis's 4.5.6; DIGEST error 6): a field distorted by a
steel door, a radiator or a magnet on the board must be detected, not trusted.

Three independent tests per sample, over whole arrays in the Rust core:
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

from .. import _core
from ..errors import NavinterpError
from .tilt import _rows3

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


def detect_magnetic_disturbance(t, mag, q_gyro, *, expected_norm: float | None = None,
                                expected_dip_deg: float | None = None, window_s: float = 1.0,
                                rate_tol_deg_s: float = 6.0, rate_rel_tol: float = 0.1, norm_tol: float = 0.05,
                                dip_tol_deg: float = 4.0,
                                persist_s: float = 0.5, margin_s: float = 0.5) -> MagneticDisturbance:
    """Flag samples where the magnetometer disagrees with the gyro or with the expected field.

    `mag` (N, 3) body frame; `q_gyro` (N, 4) body → ENU from a filter that did **not** use the
    magnetometer (tilt from gravity, heading from the gyro); `t` (N, s).
    """
    t = np.ascontiguousarray(t, dtype=np.float64)
    m = np.ascontiguousarray(_rows3(mag, "magnetometer"))
    q = np.ascontiguousarray(q_gyro, dtype=np.float64)
    if len(m) != len(t) or q.shape != (len(t), 4):
        raise NavinterpError(f"t ({len(t)}), mag {m.shape} and q_gyro {q.shape} must have N samples")
    # the tests over whole arrays in the Rust core (`navinterp_core::attitude::disturbance`); the
    # numpy formulation it replaced is the reference in tests/attitude/test_disturbance_port.py
    try:
        mask, reason, rate, norm, dip, b0, d0 = _core.magnetic_disturbance(
            t, m, q, expected_norm=None if expected_norm is None else float(expected_norm),
            expected_dip_deg=None if expected_dip_deg is None else float(expected_dip_deg), window_s=window_s,
            rate_tol_deg_s=rate_tol_deg_s, rate_rel_tol=rate_rel_tol, norm_tol=norm_tol, dip_tol_deg=dip_tol_deg,
            persist_s=persist_s, margin_s=margin_s)
    except ValueError as e:
        raise NavinterpError(f"magnetic disturbance detection: {e}") from None
    return MagneticDisturbance(t, mask, reason, rate, norm, dip, b0, d0)
