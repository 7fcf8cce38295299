"""navinterp: reconstruct the travelled path from logged inertial and magnetic sensor data and a
few known positions.

Data flows one way: `readers` (files -> Recording, Fixes, Reference) -> `corrections` (raw counts
-> corrected SI values) -> orientation (`orient`) -> estimation (`interpolate`, giving a `Solution`)
-> `export` (`Solution.write`).

    ds = navinterp.read("walk.txt")
    sol = navinterp.interpolate(ds.recording, ds.fixes)     # method="auto"
    sol.write("out")                                         # path.csv, residuals.csv, calibration.*

`interpolate` and `orient` are imported on first use (they load scipy), so `import navinterp`
stays quick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import readers
from .board import BoardDescription
from .errors import BadLine, FormatError, MalformedLinesError, MissingTimeBaseError, NavinterpError
from .model import Channel, Dataset, Fixes, LocalFrame, RateStats, Recording, Reference
from .readers import FORMATS, detect_format, read, read_fixes
from .solution import Parameter, Solution

__version__ = "0.1.0"

__all__ = [
    "FORMATS",
    "BadLine",
    "BoardDescription",
    "Channel",
    "Dataset",
    "Fixes",
    "FormatError",
    "LocalFrame",
    "MalformedLinesError",
    "MissingTimeBaseError",
    "NavinterpError",
    "Parameter",
    "RateStats",
    "Recording",
    "Reference",
    "Solution",
    "__version__",
    "batch",
    "detect_format",
    "interpolate",
    "orient",
    "read",
    "read_fixes",
    "readers",
]

if TYPE_CHECKING:  # for type checkers and the API reference; imported on first use at run time
    from .attitude.orientation import orient
    from .estimate.methods import interpolate

_LAZY = {"interpolate": "navinterp.estimate.methods", "orient": "navinterp.attitude.orientation"}


def __getattr__(name: str):
    if name == "batch":  # the subpackage, callable: navinterp.batch(rows, output, n_jobs=..., client=...)
        import importlib

        return importlib.import_module("navinterp.batch")
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY, "batch"})
