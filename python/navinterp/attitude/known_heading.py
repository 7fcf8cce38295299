"""Heading interpolation from known headings (the thesis's 4.5.5): the gyro-integrated heading
drifts with the residual offset of the rate about the vertical; known headings at some times (or
known heading changes between two times) pin it down, and the correction in between is an
interpolation — equivalently an estimate of that offset.

Conventions: yaw ψ (rad) is the ENU angle of the body x axis, counter-clockwise from east
(compass heading = π/2 − ψ); attitudes q are (w, x, y, z) body → ENU. A heading correction c(t)
is a rotation about ENU up applied on the navigation side: q_c = Rz(c(t)) ⊗ q, which leaves the
tilt untouched. If the gyro's rate about up reads too high by b_up (rad/s), the integrated yaw
grows by b_up·t too much and c(t) = c0 − b_up·(t − t0): the slope of the correction is minus the
vertical gyro offset. (For a board that stays near level, b_up is the z gyro offset.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import NavinterpError
from ..model import Fixes
from .tilt import from_rotation, to_rotation, wrap, yaw


@dataclass
class HeadingCorrection:
    """`q` the corrected attitudes (N, 4) body → ENU; `correction` c(t) (N, rad) added to the yaw;
    `offset_up` the estimated offset of the gyro rate about up (rad/s; one value for mode "offset",
    one per interval between known headings for "piecewise"); `residuals` (rad) the known minus the
    corrected heading at the known times (zero for "piecewise", which passes through them)."""

    q: np.ndarray
    correction: np.ndarray
    offset_up: np.ndarray
    residuals: np.ndarray
    mode: str


def _yaw_at(t: np.ndarray, q: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The unwrapped yaw of q, linearly interpolated at `times`."""
    psi = np.unwrap(yaw(q))
    return np.interp(times, t, psi)


def correct_heading(t, q, known_t, known_yaw, mode: str = "piecewise") -> HeadingCorrection:
    """Correct the heading of attitudes q (N, 4, body → ENU, e.g. from `orient(...,
    use_magnetometer=False)`) at times t (N, s) so that it matches known yaws (rad, ENU) at
    `known_t` (s, inside the recording).

    mode "piecewise": c(t) linear between the known times (held outside) — a constant vertical gyro
    offset per interval, passing exactly through every known heading. mode "offset": one constant
    offset and one heading offset for the whole recording by least squares (c0 only, when a single
    heading is known). Differences are unwrapped: consecutive known headings must not differ from
    the integrated heading's change by more than 180°.
    """
    t = np.asarray(t, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    kt = np.atleast_1d(np.asarray(known_t, dtype=np.float64))
    ky = np.atleast_1d(np.asarray(known_yaw, dtype=np.float64))
    if q.shape != (len(t), 4):
        raise NavinterpError(f"q must have shape ({len(t)}, 4), got {q.shape}")
    if kt.shape != ky.shape or kt.size == 0:
        raise NavinterpError(f"known_t {kt.shape} and known_yaw {ky.shape} must be equally long and not empty")
    if np.any(np.diff(kt) <= 0) or kt[0] < t[0] or kt[-1] > t[-1]:
        raise NavinterpError("known times must be strictly increasing and inside the recording")
    if mode not in ("piecewise", "offset"):
        raise NavinterpError(f"mode must be 'piecewise' or 'offset', got {mode!r}")
    r = np.unwrap(wrap(ky - _yaw_at(t, q, kt)))  # wanted correction at the known times
    if mode == "piecewise":
        c = np.interp(t, kt, r)
        offset = -np.diff(r) / np.diff(kt) if kt.size > 1 else np.zeros(0)
        fitted = r
    else:
        if kt.size == 1:
            coef = np.array([r[0], 0.0])
        else:
            A = np.column_stack([np.ones_like(kt), kt - t[0]])
            coef = np.linalg.lstsq(A, r, rcond=None)[0]
        c = coef[0] + coef[1] * (t - t[0])
        offset = np.array([-coef[1]])
        fitted = coef[0] + coef[1] * (kt - t[0])
    qc = from_rotation(Rotation.from_euler("z", c[:, None]) * to_rotation(q))
    return HeadingCorrection(qc, c, offset, r - fitted, mode)


def offset_from_heading_changes(t, q, t_start, t_end, change) -> tuple[float, float]:
    """The vertical gyro offset (rad/s) from known heading changes: for each pair of times
    (t_start[i], t_end[i]) with a known yaw change `change[i]` (rad, counter-clockwise positive),
    the integrated yaw change exceeds the known one by b_up·(t_end − t_start); least squares over
    all pairs. Returns (b_up, its standard error from the residuals; NaN for one pair). Correct the
    attitude with `remove_offset`."""
    t = np.asarray(t, dtype=np.float64)
    ts, te, d = (np.atleast_1d(np.asarray(x, dtype=np.float64)) for x in (t_start, t_end, change))
    if not (ts.shape == te.shape == d.shape) or ts.size == 0 or np.any(te <= ts):
        raise NavinterpError("t_start, t_end, change must be equally long, with t_end > t_start")
    excess = (_yaw_at(t, q, te) - _yaw_at(t, q, ts)) - d
    dur = te - ts
    b = float(np.sum(excess * dur) / np.sum(dur**2))
    if ts.size < 2:
        return b, float("nan")
    res = excess - b * dur
    return b, float(np.sqrt(np.sum(res**2) / (ts.size - 1) / np.sum(dur**2)))


def remove_offset(t, q, offset_up: float, t0: float | None = None) -> np.ndarray:
    """Attitudes q with a vertical gyro offset (rad/s) removed: q_c = Rz(−b_up·(t − t0)) ⊗ q."""
    t = np.asarray(t, dtype=np.float64)
    t0 = t[0] if t0 is None else t0
    return from_rotation(Rotation.from_euler("z", (-offset_up * (t - t0))[:, None]) * to_rotation(np.asarray(q)))


def headings_between_fixes(fixes: Fixes) -> tuple[np.ndarray, np.ndarray]:
    """(times, yaws): the ENU direction of travel atan2(Δnorth, Δeast) between consecutive fixes,
    at the midpoint time of each pair. It is the board's heading only where the board's x axis
    points along the walk and the path between the two fixes is straight (the thesis walk: out
    and back); pairs less than 1 cm apart are skipped (no direction)."""
    p = fixes.position
    d = np.diff(p[:, :2], axis=0)
    ok = np.all(np.isfinite(d), axis=1) & (np.hypot(d[:, 0], d[:, 1]) > 0.01)
    tm = 0.5 * (fixes.t[1:] + fixes.t[:-1])
    return tm[ok], np.arctan2(d[ok, 1], d[ok, 0])
