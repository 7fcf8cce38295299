"""A navigation-frame acceleration bias on each moving segment between two rests: a constant and
a rate (it may drift linearly within the segment).

Why: a free-moving board's attitude is never exact; a tilt error of θ leaks g·θ of gravity into the
horizontal acceleration (0.17 m/s² per degree), and it changes as the filter is pulled between
rests. Body-frame offsets cannot absorb it once the board turns. Between two rests, though, the
velocity is known to start and end at zero (the zero-velocity pseudo-fixes) — exactly what makes a
segment's mean leak observable, and the position fix at a rest its drift. So each segment
k = (a, b), L = b − a, gets unknowns b_k (m/s²) and r_k (m/s³) per horizontal axis (ENU x, y): the
acceleration error b_k + r_k·(t − a) inside the segment, entering the position and velocity as

    b_k:  P = (t − a)²/2,  V = t − a          inside; L²/2 + L·(t − b),  L        after
    r_k:  P = (t − a)³/6,  V = (t − a)²/2     inside; L³/6 + L²/2·(t − b), L²/2  after

(0 before the segment). Linear, like every other unknown of the double-integration model.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

HORIZONTAL = (0, 1)


@dataclass(frozen=True)
class SegmentBias:
    segments: tuple[tuple[float, float], ...]  # (start, end) s of each moving segment
    axes: tuple[int, ...] = HORIZONTAL
    order: int = 1  # 0: a constant per segment; 1: a constant and a rate
    lowest: int = 0  # 1: the rate only (where a constant offset is an unknown already)

    @classmethod
    def between(cls, rests: list[tuple[float, float]], order: int = 1) -> SegmentBias:
        """The moving segments between consecutive rests (start, end) s."""
        return cls(tuple((rests[i][1], rests[i + 1][0]) for i in range(len(rests) - 1)), order=order)

    @property
    def terms(self) -> list[tuple[int, int]]:
        """(segment, degree) of each basis function, in column order."""
        return [(k, d) for k in range(len(self.segments)) for d in range(self.lowest, self.order + 1)]

    @property
    def names(self) -> list[str]:
        kinds = ("accel_bias", "accel_bias_rate")
        return [f"{kinds[d]}_seg{k}_{'xyz'[a]}" for k, d in self.terms for a in self.axes]

    @property
    def descriptions(self) -> list[str]:
        kinds = ("", "rate of the ")
        return [f"{kinds[d]}navigation-frame acceleration bias on a moving segment" for _, d in self.terms
                for _ in self.axes]

    @property
    def units(self) -> list[str]:
        return [("m/s^2", "m/s^3")[d] for _, d in self.terms for _ in self.axes]

    def __len__(self) -> int:
        return len(self.terms) * len(self.axes)

    def prior_sigma(self, sigma_m_s2: float) -> np.ndarray:
        """Prior std per unknown: `sigma_m_s2` for a constant, `sigma_m_s2 / L` for a rate (at
        most that much change over the segment)."""
        out = [sigma_m_s2 / (self.segments[k][1] - self.segments[k][0]) ** d for k, d in self.terms]
        return np.repeat(out, len(self.axes))

    def basis(self, t: np.ndarray, velocity: bool = False) -> np.ndarray:
        """(len(t), number of terms): each term's position (or, with `velocity`, velocity) at `t`."""
        t = np.asarray(t, dtype=float)[:, None]
        k = np.array([k for k, _ in self.terms])
        d = np.array([d for _, d in self.terms])[None, :]
        a = np.array([self.segments[i][0] for i in k])[None, :]
        b = np.array([self.segments[i][1] for i in k])[None, :]
        inside = np.clip(t - a, 0.0, b - a)  # time spent in the segment so far
        after = np.maximum(t - b, 0.0)
        if velocity:
            return np.where(d == 0, inside, inside**2 / 2)
        return np.where(d == 0, inside**2 / 2 + (b - a) * after, inside**3 / 6 + (b - a) ** 2 / 2 * after)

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

    def position_columns(self, t: np.ndarray) -> np.ndarray:
        """The position columns on every navigation axis at `t`: (3, len(t), len(self)), zero on
        the axes the block has none of."""
        P = self.basis(t)
        out = np.zeros((3, len(P), len(self)))
        na = len(self.axes)
        for j, a in enumerate(self.axes):
            out[a][:, j::na] = P
        return out

    def add_to(self, t: np.ndarray, b: np.ndarray, position: np.ndarray, velocity: np.ndarray) -> None:
        """Add the segments' contribution for unknowns `b` (len(self)) to (N, 3) position/velocity.
        O(N·(axes + order)), not O(N·segments), for many segments: those a sample is past enter
        through prefix sums of their end values (the segments do not overlap and are sorted)."""
        t = np.asarray(t, dtype=float)
        starts = np.array([a for a, _ in self.segments])
        ends = np.array([e for _, e in self.segments])
        if len(self.segments) <= 4 or np.any(starts[1:] < ends[:-1]):  # few (or overlapping): the columns
            self._add_to_dense(t, b, position, velocity)
            return
        t0 = t[0]
        rel_a, rel_b = starts - t0, ends - t0  # relative times keep the sums' terms small
        tt = t - t0
        past = np.searchsorted(ends, t, side="right")  # segments the sample is past
        current = np.minimum(past, len(self.segments) - 1)
        inside = (past < len(self.segments)) & (t >= starts[current])
        na = len(self.axes)
        L = ends - starts
        for j, a in enumerate(self.axes):
            coef = b[j::na].reshape(len(self.segments), -1)  # (segment, degree from `lowest`)
            p_end = np.zeros(len(self.segments))
            v_end = np.zeros(len(self.segments))
            for col, d in enumerate(range(self.lowest, self.order + 1)):
                p_end += coef[:, col] * L ** (d + 2) / ((d + 1) * (d + 2))
                v_end += coef[:, col] * L ** (d + 1) / (d + 1)
            s1 = np.concatenate([[0.0], np.cumsum(p_end - v_end * rel_b)])
            s2 = np.concatenate([[0.0], np.cumsum(v_end)])
            pos = s1[past] + tt * s2[past]
            vel = s2[past].copy()
            u = np.where(inside, tt - rel_a[current], 0.0)
            for col, d in enumerate(range(self.lowest, self.order + 1)):
                c = np.where(inside, coef[current, col], 0.0)
                pos += c * u ** (d + 2) / ((d + 1) * (d + 2))
                vel += c * u ** (d + 1) / (d + 1)
            position[:, a] += pos
            velocity[:, a] += vel

    def _add_to_dense(self, t, b, position, velocity) -> None:
        """The same term by term (few segments): a handful of passes over the samples per term."""
        na = len(self.axes)
        for i, (k, d) in enumerate(self.terms):
            a, e = self.segments[k]
            inside = np.clip(t - a, 0.0, e - a)
            after = np.maximum(t - e, 0.0)
            L = e - a
            p = inside ** (d + 2) / ((d + 1) * (d + 2)) + L ** (d + 1) / (d + 1) * after
            v = inside ** (d + 1) / (d + 1)
            for j, ax in enumerate(self.axes):
                c = b[i * na + j]
                if c:
                    position[:, ax] += c * p
                    velocity[:, ax] += c * v


class OffsetDrift(SegmentBias):
    """A linear drift of the acceleration offset over the whole recording (the rate term of one
    segment spanning it; the constant is the model's offset already). On a parallel board the
    navigation axes are the body's, so it is the accelerometer's own drift (bias instability)."""

    @classmethod
    def over(cls, t0: float, t1: float, axes: tuple[int, ...]) -> OffsetDrift:
        return cls(((t0, t1),), axes, order=1, lowest=1)

    @property
    def names(self) -> list[str]:
        return [f"accel_offset_drift_{'xyz'[a]}" for a in self.axes]

    @property
    def descriptions(self) -> list[str]:
        return [f"drift of the acceleration offset over the recording, navigation {'xyz'[a]}" for a in self.axes]


class AccelerationError(SegmentBias):
    """What a strapdown model leaves out — the tilt's random walk leaking gravity, the
    accelerometer's bias instability — as a navigation-frame acceleration error held constant
    between knots (those of the wandering gyro offset), each with a prior of a few mm/s². Without
    it a long walk's fixes are met by bending the calibration instead (accelerometer scales of
    0.9, a heading turned by degrees)."""

    @classmethod
    def between_knots(cls, knots: np.ndarray, axes: tuple[int, ...]) -> AccelerationError:
        return cls(tuple((float(a), float(b)) for a, b in pairwise(knots)), axes, order=0)

    @property
    def names(self) -> list[str]:
        return [f"accel_error_seg{k}_{'xyz'[a]}" for k, _ in self.terms for a in self.axes]

    @property
    def descriptions(self) -> list[str]:
        return [f"navigation-frame acceleration error between knots {k} and {k + 1}, {'xyz'[a]} (not modelled "
                "otherwise)" for k, _ in self.terms for a in self.axes]
