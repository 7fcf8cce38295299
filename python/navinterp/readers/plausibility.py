"""Are the declared units believable? A check on the readings, for the readers' notes.

- accelerometer (m/s²): the median of |a| over the recording is the specific force of a body that
  is, on average, not accelerating: g. Outside 0.7–1.3 g it is named — |a| ≈ 1 is an accelerometer
  in g labelled m/s², |a| ≈ 1000 one in mg.
- magnetometer (µT): the Earth's field is 22–67 µT at the surface (World Magnetic Model's range);
  a median |m| outside 10–100 µT is named (≈ 0.5: gauss labelled µT; ≈ 50 000: nT). A
  magnetometer with hard iron can read beyond that range: the warning says to check.

Raw channels (counts) are not judged.
"""

from __future__ import annotations

import numpy as np

from ..model import Recording
from ..units import STANDARD_GRAVITY

ACCEL_RANGE_G = (0.7, 1.3)
MAG_RANGE_UT = (10.0, 100.0)


def _median_norm(data: np.ndarray) -> float:
    d = np.asarray(data, dtype=float)
    n = np.linalg.norm(d[np.isfinite(d).all(axis=1)], axis=1)
    return float(np.median(n)) if n.size else float("nan")


def unit_warnings(recording: Recording) -> list[str]:
    """One warning per channel whose magnitude does not fit its declared unit (see the module)."""
    out = []
    if "accelerometer" in recording and recording["accelerometer"].unit == "m/s^2":
        a = _median_norm(recording["accelerometer"].data)
        lo, hi = ACCEL_RANGE_G
        if np.isfinite(a) and not lo * STANDARD_GRAVITY <= a <= hi * STANDARD_GRAVITY:
            guess = (" — about 1: an accelerometer in g labelled m/s²?" if 0.7 <= a <= 1.3 else
                     " — about 1000: in mg?" if 700 <= a <= 1300 else "")
            out.append(f"warning: accelerometer: median |a| = {a:.4g} m/s², but an accelerometer on a body that is "
                       f"on average not accelerating reads g = {STANDARD_GRAVITY:g} m/s²{guess}; check its unit")
    if "magnetometer" in recording and recording["magnetometer"].unit == "uT":
        m = _median_norm(recording["magnetometer"].data)
        lo, hi = MAG_RANGE_UT
        if np.isfinite(m) and not lo <= m <= hi:
            guess = (" — about 0.5: in gauss?" if 0.1 <= m <= 1.0 else
                     " — about 50 000: in nT?" if 1e4 <= m <= 1e5 else "")
            out.append(f"warning: magnetometer: median |m| = {m:.4g} µT, outside the {lo:g}–{hi:g} µT of the Earth's "
                       f"field{guess}; check its unit (or a large hard iron)")
    return out
