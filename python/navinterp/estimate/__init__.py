"""Estimation: the path between known positions with the sensor calibration solved from them
(the thesis's "Ortsinterpolation"), and carried past the last fix.

Each method lives in its own module and returns a `Solution` (path, its uncertainty, the
calibration with standard errors, the residual at each fix).
"""

from .double_integration import DoubleIntegration, Options, TooFewFixesError
from .least_squares import Prior, RecursiveLinear, UndeterminedError, solve
from .solution import Parameter, Solution

__all__ = ["DoubleIntegration", "Options", "Parameter", "Prior", "RecursiveLinear", "Solution",
           "TooFewFixesError", "UndeterminedError", "solve"]
