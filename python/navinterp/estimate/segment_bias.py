"""A navigation-frame acceleration bias, constant on each moving segment between two rests.

Why: a free-moving board's attitude is never exact; a tilt error of θ leaks g·θ of gravity into the
horizontal acceleration (0.17 m/s² per degree), and it changes as the filter is pulled between
rests. Body-frame offsets cannot absorb it once the board turns. Between two rests, though, the
velocity is known to start and end at zero (the zero-velocity pseudo-fixes) — exactly what makes a
segment's mean leak observable. So each segment k = (a, b) gets an unknown b_k per horizontal
axis (ENU x, y), entering the position as b_k·P_k(t) and the velocity as b_k·V_k(t):

    P_k(t) = 0 (t ≤ a),  (t − a)²/2 (a < t ≤ b),  (b − a)²/2 + (b − a)(t − b) (t > b)
    V_k(t) = 0,          t − a,                   b − a

Linear, like every other unknown of the double-integration model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HORIZONTAL = (0, 1)


@dataclass(frozen=True)
class SegmentBias:
    segments: tuple[tuple[float, float], ...]  # (start, end) s of each moving segment
    axes: tuple[int, ...] = HORIZONTAL

    @classmethod
    def between(cls, rests: list[tuple[float, float]]) -> SegmentBias:
        """The moving segments between consecutive rests (start, end) s."""
        return cls(tuple((rests[i][1], rests[i + 1][0]) for i in range(len(rests) - 1)))

    @property
    def names(self) -> list[str]:
        return [f"accel_bias_seg{k}_{'xyz'[a]}" for k in range(len(self.segments)) for a in self.axes]

    def __len__(self) -> int:
        return len(self.segments) * len(self.axes)

    def basis(self, t: np.ndarray, velocity: bool = False) -> np.ndarray:
        """(len(t), number of segments): P_k(t), or V_k(t) with `velocity`."""
        t = np.asarray(t, dtype=float)[:, None]
        a = np.array([s[0] for s in self.segments])[None, :]
        b = np.array([s[1] for s in self.segments])[None, :]
        inside = np.clip(t - a, 0.0, b - a)
        if velocity:
            return inside
        return inside**2 / 2 + (b - a) * np.maximum(t - b, 0.0)

    def columns(self, t: np.ndarray, axis: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Design columns (rows, len(self)) for equation rows at times `t` on navigation `axis`,
        position rows or (where `velocity`) velocity rows."""
        P, V = self.basis(t), self.basis(t, velocity=True)
        B = np.where(np.asarray(velocity)[:, None], V, P)
        out = np.zeros((len(t), len(self)))
        na = len(self.axes)
        for j, a in enumerate(self.axes):
            out[:, j::na] = np.where((np.asarray(axis) == a)[:, None], B, 0.0)
        return out

    def add_to(self, t: np.ndarray, b: np.ndarray, position: np.ndarray, velocity: np.ndarray) -> None:
        """Add the segments' contribution for biases `b` (len(self)) to (N, 3) position/velocity."""
        P, V = self.basis(t), self.basis(t, velocity=True)
        na = len(self.axes)
        for j, a in enumerate(self.axes):
            position[:, a] += P @ b[j::na]
            velocity[:, a] += V @ b[j::na]
