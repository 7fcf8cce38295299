"""Normal gravity and the Earth's rotation in a local ENU frame: the navigation filter's model of
the Earth (the same formulas as `navinterp_core::filter::mechanization`, whose tests pin them)."""

from __future__ import annotations

import numpy as np

EARTH_RATE_RAD_S = 7.292115e-5  # WGS-84


def normal_gravity(lat_rad: float, height_m: float = 0.0) -> float:
    """Normal gravity (m/s²): Somigliana's formula on WGS-84 with the free-air gradient."""
    s2 = np.sin(lat_rad) ** 2
    return float(9.7803253359 * (1 + 0.00193185265241 * s2) / np.sqrt(1 - 0.00669437999013 * s2) - 3.086e-6 * height_m)


def earth_rate_enu(lat_rad: float) -> np.ndarray:
    """The Earth's rotation (rad/s) in ENU at latitude `lat_rad`."""
    return EARTH_RATE_RAD_S * np.array([0.0, np.cos(lat_rad), np.sin(lat_rad)])
