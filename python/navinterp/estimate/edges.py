"""Fixes at the recording's edges, handled in one place for every method (`navinterp.interpolate`).

A fix within `edge_tolerance` of the first or last sample — two median sample intervals, at least
1 ms and at most 1 s — but outside the recording is taken at that sample: a GPS fix 0.2 s before
the first sample of a 1–5 Hz animal tag (the tag and the GPS start on their own clocks), a fix written to
the µs (37.986568 s for a last sample at 37.98656769 s), or a board log's end fix at its duration
(the board log has no time stamps: sample i stands for [iΔt, (i+1)Δt), so its span ends at the
duration, one Δt after its last sample — a fix up to there, plus the tolerance, is taken at the last
sample). Fixes farther outside are dropped, with a note naming how
many and their times (GNSS logs routinely have fixes before the IMU starts); an error only when no
fix is left inside (the method then says how many it needs)."""

from __future__ import annotations

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording

EDGE_TOLERANCE_MIN_S = 1e-3
EDGE_TOLERANCE_MAX_S = 1.0  # beyond a second the mover has gone too far for the fix to stand at the edge
EDGE_TOLERANCE_INTERVALS = 2.0
# formats without time stamps, whose span ends one sample interval after the last sample (the duration)
SPAN_TO_DURATION = ("board-log",)


def edge_tolerance(recording: Recording) -> float:
    """How far (s) outside the first or last sample a fix is still taken at that sample."""
    t = recording.t
    reach = EDGE_TOLERANCE_INTERVALS * float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return min(max(reach, EDGE_TOLERANCE_MIN_S), EDGE_TOLERANCE_MAX_S)


def _times(t: np.ndarray) -> str:
    shown = ", ".join(f"{v:.6g} s" for v in t[:5])
    return shown + (f" … ({len(t)} in all)" if len(t) > 5 else "")


def fixes_inside(recording: Recording, fixes: Fixes) -> tuple[Fixes, list[str], dict]:
    """The fixes to use on `recording`, the notes saying what was moved or dropped, and a record of
    it (`{"moved": [(from s, to s)], "dropped": [t s], "tolerance_s": tol}`)."""
    t0, t1 = float(recording.t[0]), float(recording.t[-1])
    tol = edge_tolerance(recording)
    beyond = 0.0  # how far past the last sample the recording's span reaches
    if recording.metadata.get("format") in SPAN_TO_DURATION and len(recording.t) > 1:
        beyond = float(np.median(np.diff(recording.t)))
    t = fixes.t.copy()
    moved = []
    # at most one fix per edge is moved onto the sample (the closest), and only where none is already
    for edge, side, reach in ((t0, t < t0, tol), (t1, t > t1, beyond + tol)):
        near = np.flatnonzero(side & (np.abs(t - edge) <= reach))
        if near.size and not np.any(t == edge):
            k = near[np.argmin(np.abs(t[near] - edge))]
            moved.append((float(t[k]), edge))
            t[k] = edge
    inside = (t >= t0) & (t <= t1)
    notes = []
    for was, now in moved:
        span = " (the log's span ends one sample interval after it)" if beyond and now == t1 else ""
        notes.append(f"the fix at {was:.9g} s, {abs(was - now) * 1e3:.3g} ms outside the recording, is taken at its "
                     f"{'first' if now == t0 else 'last'} sample ({now:.9g} s{span}; edge tolerance {tol * 1e3:.3g} "
                     "ms: two median sample intervals, at least 1 ms and at most 1 s)")
    dropped = fixes.t[~inside]
    record = {"moved": moved, "dropped": dropped.tolist(), "tolerance_s": tol}
    if dropped.size:
        span = f"{t0:.6g} .. {t1 + beyond:.6g} s"
        notes.append(f"{dropped.size} of {len(fixes)} fixes lie outside the recording ({span}) by more than "
                     f"{tol * 1e3:.3g} ms and are not used: {_times(dropped)}")
    if not inside.any():
        raise NavinterpError(f"none of the {len(fixes)} fixes ({_times(fixes.t)}) lies within the recording "
                             f"({t0:.6g} .. {t1:.6g} s, edge tolerance {tol * 1e3:.3g} ms): are they on its time base?")
    if not moved and inside.all():
        return fixes, notes, record
    out = fixes.select(np.flatnonzero(inside))
    out.t = t[inside]
    return out, notes, record
