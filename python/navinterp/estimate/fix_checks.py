"""What the double-integration methods need of the fixes and the recording before fitting: enough
fixes per axis (`check_fixes`, raising `TooFewFixesError` with what is missing), whether the
recording starts or ends at rest (`detect_rest`), the first offset estimate subtracted before
anything is summed (`first_offset`, DIGEST error 3)."""

from __future__ import annotations

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording
from .linear_model import AXES, GRAVITY


class TooFewFixesError(NavinterpError):
    """A method needs more fixes than it was given; the message says which are missing."""



def detect_rest(recording: Recording, seconds: float = 1.0, at: str = "start") -> bool:
    """True when the first (`at="start"`) or last (`at="end"`) `seconds` look static: the
    accelerometer norm varies by less than 0.6 m/s² and (if there is a gyro) the angular rate
    varies by less than 0.02 rad/s (std per axis; the rate itself may carry an uncalibrated offset).
    A board moving smoothly at constant velocity looks the same: `Options.start_at_rest` and
    `end_at_rest` say otherwise."""
    t = recording.t
    if at == "start":
        part = slice(0, max(2, int(np.searchsorted(t, t[0] + seconds))))
    elif at == "end":
        part = slice(min(len(t) - 2, int(np.searchsorted(t, t[-1] - seconds, side="right"))), len(t))
    else:
        raise ValueError(f"at must be 'start' or 'end', got {at!r}")
    a = recording["accelerometer"].data[part]
    still = np.ptp(np.linalg.norm(a, axis=1)) < 0.6
    if "gyroscope" in recording:
        still &= bool(np.all(recording["gyroscope"].data[part].std(axis=0) < 0.02))
    return bool(still)


def first_offset(accel: np.ndarray, attitude: np.ndarray | None) -> np.ndarray:
    """A first estimate of the accelerometer offset (body, m/s²): the mean measured specific force
    minus the mean of gravity seen in the body frame, i.e. assuming the mean acceleration over the
    recording is small. Only centers the sums; the fit finds the rest."""
    up = -GRAVITY
    if attitude is None:
        return accel.mean(axis=0) - up
    # up seen in the body frame: Cᵀ·e_z, the last row of C(q) (q = w, x, y, z; body → navigation)
    w, x, y, z = (attitude[:, i] for i in range(4))
    n2 = w * w + x * x + y * y + z * z
    body_up = np.column_stack([2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]) / n2[:, None]
    return accel.mean(axis=0) - up[2] * body_up.mean(axis=0)


def check_fixes(fixes: Fixes, recording: Recording, needed: int, method: str, why: str) -> list[int]:
    """The navigation axes the fixes constrain; errors naming what is missing."""
    t0, t1 = recording.t[0], recording.t[-1]
    out = fixes.outside(t0, t1)
    if out.size:
        times = ", ".join(f"{fixes.t[i]:.3f} s" for i in out[:5])
        raise NavinterpError(f"{method}: {out.size} fixes lie outside the recording ({t0:.3f} .. {t1:.3f} s): "
                             f"{times}{' …' if out.size > 5 else ''}; drop them or choose fixes inside it")
    axes = []
    for a, name in enumerate(AXES):
        known = np.isfinite(fixes.position[:, a])
        if not known.any():
            continue
        distinct = np.unique(fixes.t[known])
        if len(distinct) < needed:
            have = ", ".join(f"{v:g} s" for v in distinct)
            raise TooFewFixesError(
                f"{method} needs fixes at {needed} or more distinct times on every axis it estimates ({why}); "
                f"axis {name} has {len(distinct)} ({have}): add {needed - len(distinct)} more, e.g. a point passed "
                f"at a known time between them")
        axes.append(a)
    if not axes:
        raise TooFewFixesError(f"{method}: no fix gives any coordinate")
    return axes

