"""Sensor axes declared by name — `FLU`, `FRU`, `NED`, `ENU`, `RFU` … — and their conversion to
navinterp's body frame, forward-left-up (x forward, y left, z up: right-handed).

A name is three letters, one per file axis x, y, z: F(orward)/B(ack), L(eft)/R(ight), U(p)/D(own),
or the navigation letters N/S, E/W for a body level and facing north (N = forward, E = right,
S = back, W = left), as tagtools (`axes` attribute, frame FRU/NEU) and aviation (NED) name them.
Each axis must appear once. A left-handed name (FRU, NEU: tagtools' own) is converted like any
other — the data are re-expressed on the forward-left-up axes, here by negating y — and the note
says it was left-handed: read as if right-handed, every heading would turn the wrong way.

Vector channels (accelerometer, gyroscope, magnetometer) are converted; an accelerometer reads
its specific force (+g upwards at rest) in either frame, so the conversion keeps that meaning.
"""

from __future__ import annotations

import numpy as np

from ..errors import NavinterpError

_LETTERS = {"F": (0, 1.0), "B": (0, -1.0), "L": (1, 1.0), "R": (1, -1.0), "U": (2, 1.0), "D": (2, -1.0),
            "N": (0, 1.0), "S": (0, -1.0), "W": (1, 1.0), "E": (1, -1.0)}
BODY = "FLU"


def axes_matrix(name: str) -> np.ndarray:
    """The 3×3 matrix M with v_FLU = M @ v_file for the declared `name` (rows: FLU axes)."""
    key = name.strip().upper()
    if len(key) != 3 or any(c not in _LETTERS for c in key):
        raise NavinterpError(f"axes {name!r}: three letters from F/B, L/R, U/D (or N/S, E/W), one per file axis x, y, "
                             "z, e.g. FLU, FRU, NED")
    m = np.zeros((3, 3))
    for j, c in enumerate(key):
        i, s = _LETTERS[c]
        m[i, j] = s
    if not np.allclose(np.abs(m).sum(axis=1), 1.0):
        raise NavinterpError(f"axes {name!r}: each of forward/back, left/right, up/down must appear exactly once")
    return m


def is_left_handed(name: str) -> bool:
    """True when the declared axes form a left-handed frame (determinant −1)."""
    return bool(np.linalg.det(axes_matrix(name)) < 0)


def to_body(data: np.ndarray, name: str) -> np.ndarray:
    """(N, 3) data on the declared axes re-expressed on forward-left-up."""
    return np.asarray(data, dtype=float) @ axes_matrix(name).T


def conversion_note(name: str, channels: list[str]) -> str | None:
    """What `to_body` did, for the reader's notes (None when `name` is FLU already)."""
    key = name.strip().upper()
    if axes_matrix(key).tolist() == np.eye(3).tolist():
        return None
    hand = "left-handed" if is_left_handed(key) else "right-handed"
    return (f"axes {key} ({hand}) converted to forward-left-up (x forward, y left, z up; right-handed) for "
            f"{', '.join(channels)}")
