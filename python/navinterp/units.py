"""Units: every value inside navinterp is SI; these tables convert at the edges.

Each quantity has one internal unit. `to_si(values, unit, quantity)` converts from any unit listed
for that quantity and names the accepted units when it is given another.
"""

from __future__ import annotations

import math

import numpy as np

STANDARD_GRAVITY = 9.80665  # m/s^2, the conventional g (CGPM 1901)

# quantity -> (internal unit, {accepted unit: (scale, offset)}) ; si = value * scale + offset
UNITS: dict[str, tuple[str, dict[str, tuple[float, float]]]] = {
    "time": ("s", {"s": (1.0, 0.0), "ms": (1e-3, 0.0), "us": (1e-6, 0.0), "ns": (1e-9, 0.0)}),
    "acceleration": (
        "m/s^2",
        {"m/s^2": (1.0, 0.0), "m/s2": (1.0, 0.0), "g": (STANDARD_GRAVITY, 0.0), "mg": (STANDARD_GRAVITY * 1e-3, 0.0)},
    ),
    "angular_rate": (
        "rad/s",
        {"rad/s": (1.0, 0.0), "deg/s": (math.pi / 180.0, 0.0), "dps": (math.pi / 180.0, 0.0)},
    ),
    "magnetic_field": (
        "uT",
        {"uT": (1.0, 0.0), "nT": (1e-3, 0.0), "mT": (1e3, 0.0), "T": (1e6, 0.0), "G": (100.0, 0.0),
         "mG": (0.1, 0.0)},
    ),
    "temperature": ("degC", {"degC": (1.0, 0.0), "C": (1.0, 0.0), "K": (1.0, -273.15)}),
    "length": ("m", {"m": (1.0, 0.0), "cm": (1e-2, 0.0), "mm": (1e-3, 0.0), "km": (1e3, 0.0)}),
    "pressure": ("Pa", {"Pa": (1.0, 0.0), "hPa": (100.0, 0.0), "kPa": (1e3, 0.0), "mbar": (100.0, 0.0),
                        "bar": (1e5, 0.0)}),
    "speed": ("m/s", {"m/s": (1.0, 0.0), "km/h": (1 / 3.6, 0.0), "kn": (1852 / 3600, 0.0)}),
    "angle": ("deg", {"deg": (1.0, 0.0), "rad": (180.0 / math.pi, 0.0)}),
}

# Units that mean "not converted to a physical unit": kept as they are.
RAW_UNITS = ("count", "raw")


def si_unit(quantity: str) -> str:
    return UNITS[quantity][0]


def to_si(values: np.ndarray, unit: str, quantity: str) -> np.ndarray:
    """Convert `values` given in `unit` to the internal unit of `quantity`."""
    _, table = UNITS[quantity]
    if unit in RAW_UNITS:
        return np.asarray(values, dtype=float)
    try:
        scale, offset = table[unit]
    except KeyError:
        accepted = ", ".join(list(table) + list(RAW_UNITS))
        raise ValueError(f"unit {unit!r} is not a unit of {quantity} (accepted: {accepted})") from None
    out = np.asarray(values, dtype=float) * scale
    return out + offset if offset else out
