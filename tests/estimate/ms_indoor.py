"""The ms-indoor walks as the walker tests score them: every other waypoint a fix, the others withheld."""

from __future__ import annotations

import numpy as np

import navinterp


def split(datasets, name, parity, until_end: bool = False):
    """(recording, fixes given, fixes withheld) of the walk `name`: the waypoints from the recording's
    start on (`until_end`: and up to its end), those of `parity` (0 or 1) given and the others withheld."""
    ds = navinterp.read(datasets / "ms-indoor-2.0" / name)
    r = ds.recording
    inside = ds.fixes.t >= r.t[0]
    if until_end:
        inside &= ds.fixes.t <= r.t[-1]
    fx = ds.fixes.select(inside)
    return r, fx.select(slice(parity, None, 2)), fx.select(slice(1 - parity, None, 2))


def median_withheld(sol, held) -> float:
    """The median horizontal error (m) of `sol` at the withheld waypoints."""
    return float(np.median(np.hypot(*(sol.position_at(held.t)[:, :2] - held.position[:, :2]).T)))
