"""The interpolation methods by name, and `auto`: the best method the data supports, with the
reason. Each entry states its unknowns and the fixes it needs; the implementations live in their
own modules (double_integration, heading_integration, baselines)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording
from .solution import Solution


@dataclass(frozen=True)
class Method:
    name: str
    description: str
    unknowns: str
    minimum_fixes: str
    fit: Callable[..., Solution]


METHODS: dict[str, Method] = {}


def register(name: str, description: str, unknowns: str, minimum_fixes: str):
    def deco(fn: Callable[..., Solution]) -> Callable[..., Solution]:
        METHODS[name] = Method(name, description, unknowns, minimum_fixes, fn)
        return fn

    return deco


def _attitude(recording: Recording) -> np.ndarray:
    """Attitude body → ENU per sample from the gyro-aided filter of `navinterp.attitude`."""
    try:
        attitude = importlib.import_module("navinterp.attitude")
        estimate = attitude.estimate_attitude
    except (ImportError, AttributeError):
        raise NavinterpError("free-moving methods need navinterp.attitude.estimate_attitude, which this "
                             "installation lacks; give the attitude explicitly") from None
    return estimate(recording).quaternion


@register("parallel-double", "parallel board, double integration: the board keeps its orientation, its axes "
          "are those of the fixes' frame", "per axis: scale, offset, start position (start velocity 0 at rest)",
          "3 distinct fix times per estimated axis (4 if not starting at rest)")
def _parallel_double(recording: Recording, fixes: Fixes, **options) -> Solution:
    from .double_integration import DoubleIntegration, Options

    return DoubleIntegration("parallel-double", Options(**options)).fit(recording, fixes)


@register("free-double", "free-moving board, double integration: attitude from the gyro-aided filter, specific "
          "force rotated into ENU before gravity is removed", "per body axis: scale, offset; start position and "
          "velocity", "3 distinct fix times per estimated axis (4 if not starting at rest)")
def _free_double(recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None, **options) -> Solution:
    from .double_integration import DoubleIntegration, Options

    q = _attitude(recording) if attitude is None else attitude
    return DoubleIntegration("free-double", Options(**options)).fit(recording, fixes, attitude=q)


def choose(recording: Recording, fixes: Fixes) -> tuple[str, str]:
    """The method `auto` picks, and why."""
    turning = False
    if "gyroscope" in recording:
        g = recording["gyroscope"].data
        turning = bool(np.percentile(np.linalg.norm(g - np.median(g, axis=0), axis=1), 95) > 0.2)
    if not turning:
        why = ("no gyroscope" if "gyroscope" not in recording
               else "the gyroscope shows no turning (95th percentile of the rate about its median < 0.2 rad/s)")
        return "parallel-double", f"{why}: the board kept its orientation, so the parallel-board model applies"
    if "free-double" in METHODS:
        try:
            importlib.import_module("navinterp.attitude").estimate_attitude  # noqa: B018
            return "free-double", ("the board turns (gyro rate > 0.2 rad/s): attitude from the gyro-aided filter, "
                                   "double integration with the calibration solved from the fixes")
        except (ImportError, AttributeError):
            pass
    return "parallel-double", "the board turns but no attitude filter is available: parallel board as a fallback"


def interpolate(recording: Recording, fixes: Fixes, method: str = "auto", **options) -> Solution:
    """Reconstruct the path with `method` (a name in METHODS, or "auto")."""
    reason = None
    if method == "auto":
        method, reason = choose(recording, fixes)
    if method not in METHODS:
        raise NavinterpError(f"unknown method {method!r}; methods are auto, {', '.join(METHODS)}")
    sol = METHODS[method].fit(recording, fixes, **options)
    if reason:
        sol.notes.insert(0, f"method auto chose {method}: {reason}")
    return sol
