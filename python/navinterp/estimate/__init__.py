"""Estimation: the path between known positions with the sensor calibration solved from them
(the thesis's "Ortsinterpolation"), and carried past the last fix.

Each method lives in its own module and returns a `Solution` (path, its uncertainty, the
calibration with standard errors, the residual at each fix); `navinterp.interpolate` runs them by
name. The names below are imported on first use, so that importing a submodule (the CLI's `run`)
does not load the least-squares machinery and scipy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # for type checkers; imported on first use at run time
    from .double_integration import DoubleIntegration, Options
    from .fix_checks import TooFewFixesError
    from .least_squares import Prior, RecursiveLinear, UndeterminedError, solve
    from .methods import METHODS, interpolate
    from .solution import Parameter, Solution

_LAZY = {
    "DoubleIntegration": "double_integration", "Options": "double_integration",
    "TooFewFixesError": "double_integration", "Prior": "least_squares", "RecursiveLinear": "least_squares",
    "UndeterminedError": "least_squares", "solve": "least_squares", "Parameter": "solution",
    "Solution": "solution", "interpolate": "methods", "METHODS": "methods",
}

__all__ = [  # the names of _LAZY
    "METHODS",
    "DoubleIntegration",
    "Options",
    "Parameter",
    "Prior",
    "RecursiveLinear",
    "Solution",
    "TooFewFixesError",
    "UndeterminedError",
    "interpolate",
    "solve",
]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
