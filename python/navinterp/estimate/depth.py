"""Height from a depth channel: z = −depth (m, ENU up) at every sample, with its σ.

A depth (pressure) sensor gives the vertical at every sample, where the fixes (GPS at the surface)
give it only at the surface or not at all. The surface is z = 0 of the fixes' frame unless fixes
give heights: then the offset c in z = c − depth is the median of (fix height + depth there), the
sea surface in the fixes' frame. σ: the depth sensor's, taken as `DEPTH_SIGMA_M` + `DEPTH_SIGMA_REL`
of the depth (tag pressure sensors are specified to about 0.1 m resolution and ~1 % of the reading;
an assumption, not the sensor's own figure), combined with the offset's σ when fixes give it.
Depth samples are interpolated linearly between (a 1 Hz depth on a 16 Hz recording).

Used by every method that calls `baselines.linear_z` for z: fit-tracks, gundog, parallel-heading
and free-heading."""

from __future__ import annotations

import numpy as np

from ..model import Fixes, Recording
from .animal_speed import depth_per_sample

DEPTH_SIGMA_M = 0.1
DEPTH_SIGMA_REL = 0.01


def z_from_depth(recording: Recording, fixes: Fixes, fix_sigma_m: float) -> tuple[np.ndarray, np.ndarray, str]:
    """(z (N,), σ (N,), a note) from the recording's depth channel (see the module)."""
    d = depth_per_sample(recording)
    sigma = DEPTH_SIGMA_M + DEPTH_SIGMA_REL * np.abs(d)
    known = np.isfinite(fixes.position[:, 2])
    if known.any():
        at = np.interp(fixes.t[known], recording.t, d)
        c = float(np.median(fixes.position[known, 2] + at))
        s = fixes.sigma[known, 2]
        s = np.where(np.isfinite(s), s, fix_sigma_m)
        sc = float(np.sqrt(np.mean(s**2) / known.sum()))
        note = (f"z = {c:.3g} m − depth (the surface level from {int(known.sum())} fix heights), σ "
                f"{DEPTH_SIGMA_M:g} m + {100 * DEPTH_SIGMA_REL:g} % of the depth")
        return c - d, np.sqrt(sigma**2 + sc**2), note
    return -d, sigma, (f"z = −depth from the depth channel (the surface at z = 0; no fix gives a height), σ "
                       f"{DEPTH_SIGMA_M:g} m + {100 * DEPTH_SIGMA_REL:g} % of the depth")


def height(recording: Recording, fixes: Fixes, fix_sigma_m: float) -> tuple[np.ndarray, np.ndarray, str | None]:
    """z and σ per sample: from the depth channel when the recording has one with 2 or more finite
    samples, else linear between the fixes that give a height (`baselines.linear_z`, NaN without
    any); the note says which (None for the linear one)."""
    from .baselines import linear_z

    if "depth" in recording and np.isfinite(np.asarray(recording["depth"].data, dtype=float)).sum() >= 2 \
            and recording["depth"].unit == "m":
        return z_from_depth(recording, fixes, fix_sigma_m)
    z, s = linear_z(recording, fixes, fix_sigma_m)
    return z, s, None
