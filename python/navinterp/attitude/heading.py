"""Tilt-compensated magnetic heading: roll and pitch from gravity (the accelerometer at rest reads
+g up), then the horizontal field. Replaces the thesis's three atan formulas (eqs. 4.15-4.17),
which are not roll and pitch.

Frames: body axes of the sensor; navigation ENU. Heading is the azimuth of the body x axis,
clockwise from north (radians); ENU yaw = π/2 - heading.
"""

from __future__ import annotations

import numpy as np

from ..errors import NavinterpError


def roll_pitch(acc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roll φ and pitch θ (rad) from the specific force at rest, body frame (z up when level)."""
    a = np.atleast_2d(np.asarray(acc, dtype=np.float64))
    roll = np.arctan2(a[:, 1], a[:, 2])
    pitch = np.arctan2(-a[:, 0], np.hypot(a[:, 1], a[:, 2]))
    return roll, pitch


def heading(mag: np.ndarray, acc: np.ndarray, declination: float = 0.0, unwrap: bool = True) -> np.ndarray:
    """Heading (rad, clockwise from north; true north when `declination` (rad, east positive) is
    given) from a calibrated magnetometer and the accelerometer, per sample. A series is unwrapped
    (no jumps at ±π) unless `unwrap=False`, which returns values in (-π, π]."""
    m = np.atleast_2d(np.asarray(mag, dtype=np.float64))
    a = np.atleast_2d(np.asarray(acc, dtype=np.float64))
    if m.shape != a.shape or m.shape[1] != 3:
        raise NavinterpError(f"heading needs magnetometer and accelerometer of the same (N, 3) shape, "
                             f"got {m.shape} and {a.shape}")
    up = a / np.linalg.norm(a, axis=1)[:, None]
    east = np.cross(m, up)  # field points north and down: m × up points east
    ne = np.linalg.norm(east, axis=1)
    if np.any(ne < 1e-9 * np.linalg.norm(m, axis=1)):
        raise NavinterpError("the magnetic field is parallel to gravity at some samples: heading undefined")
    east /= ne[:, None]
    north = np.cross(up, east)
    psi = np.arctan2(east[:, 0], north[:, 0]) + declination
    psi = np.unwrap(psi) if unwrap and len(psi) > 1 else np.angle(np.exp(1j * psi))
    return psi
