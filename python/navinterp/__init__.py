"""navinterp: reconstruct the travelled path from logged inertial and magnetic sensor data and a
few known positions.

Data flows one way: `readers` (files -> Recording, Fixes, Reference) -> `corrections` (raw counts
-> corrected SI values) -> orientation -> estimation -> `export`.
"""

from . import readers
from .board import BoardDescription
from .errors import BadLine, FormatError, MalformedLinesError, MissingTimeBaseError, NavinterpError
from .model import Channel, Dataset, Fixes, LocalFrame, RateStats, Recording, Reference
from .readers import FORMATS, detect_format, read, read_fixes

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
    "RateStats",
    "Recording",
    "Reference",
    "__version__",
    "detect_format",
    "read",
    "read_fixes",
    "readers",
]
