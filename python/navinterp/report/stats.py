"""Numbers the report and the figures show: error against a reference and its statistics, and
attitude as roll/pitch/yaw."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from ..model import Reference
from ..solution import Solution


@dataclass
class ReferenceErrors:
    """path − reference (m) at the reference times inside the path; `norm` over `norm_axes`."""

    t: np.ndarray
    error: np.ndarray  # (n, 3), NaN where the path or the reference has no value on that axis
    norm: np.ndarray
    norm_axes: str


def reference_errors(solution: Solution, reference: Reference) -> ReferenceErrors:
    if reference.position is None:
        raise NavinterpError("the reference has no positions to compare the path with")
    if reference.frame_name != solution.frame_name:
        raise NavinterpError(f"the reference is in frame {reference.frame_name!r}, the path in "
                             f"{solution.frame_name!r}")
    inside = (reference.t >= solution.t[0]) & (reference.t <= solution.t[-1])
    t = reference.t[inside]
    err = solution.position_at(t) - reference.position[inside]
    axes = [j for j in range(3) if np.isfinite(err[:, j]).any()]
    if not axes:
        raise NavinterpError("the path and the reference share no axis with values")
    norm = np.sqrt(np.sum(err[:, axes] ** 2, axis=1))
    return ReferenceErrors(t, err, norm, ", ".join("xyz"[j] for j in axes))


def error_statistics(e: ReferenceErrors, solution: Solution) -> dict[str, dict[str, float]]:
    """RMS, median, max of |error| (m) and their count: over all, between the fixes, after the last."""
    out = {}
    ext = e.t > solution.last_fix_time
    for name, sel in (("all", np.ones_like(ext)), ("interpolated", ~ext), ("extrapolated", ext)):
        v = e.norm[sel]
        v = v[np.isfinite(v)]
        out[name] = {"n": int(v.size),
                     "rms": float(np.sqrt(np.mean(v**2))) if v.size else float("nan"),
                     "median": float(np.median(v)) if v.size else float("nan"),
                     "max": float(v.max()) if v.size else float("nan")}
    return out


def sigma_coverage(e: ReferenceErrors, solution: Solution) -> dict:
    """How well the path's σ covers the reference (a simulation's truth, withheld fixes): the
    fraction of axis values with |error| within 1σ, 2σ, 3σ and the NEES per axis (mean of
    (error/σ)²: 1 when σ is right), σ interpolated at the reference times
    (`navinterp.estimate.uncertainty.coverage`)."""
    from ..estimate.uncertainty import coverage

    t = e.t - float(solution.metadata.get("time_offset_s", 0.0))
    sig = np.column_stack([np.interp(t, solution.t, solution.position_sigma[:, a], left=np.nan, right=np.nan)
                           for a in range(3)])
    return coverage(e.error, sig)


def euler_degrees(q: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) in degrees of quaternions (w, x, y, z) body → ENU: yaw about z, then pitch
    about the new y, then roll about the new x (intrinsic z-y'-x'')."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q, dtype=float)
    ok = np.isfinite(q).all(axis=1)
    out = np.full((len(q), 3), np.nan)
    if ok.any():
        zyx = Rotation.from_quat(q[ok][:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)
        out[ok] = zyx[:, ::-1]
    return out
