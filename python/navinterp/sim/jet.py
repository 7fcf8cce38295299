"""Jets: a sampled quantity with its first two time derivatives, carried through sums, products and
compositions by the chain rule, so that every simulated trajectory has *exact* derivatives (no
finite differences anywhere in the truth).

Also the smooth step used for every start, stop and turn: the septic smoothstep
S(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, 0 before τ = 0 and 1 after τ = 1, whose first three
derivatives vanish at both ends (so acceleration and jerk are continuous: a strapdown integrator's
high-order scheme sees no kinks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

_S = Polynomial([0, 0, 0, 0, 35, -84, 70, -20])
_IS = _S.integ()  # ∫₀^τ S, = 1/2 at τ = 1


@dataclass
class Jet:
    """Value `v` and time derivatives `d1`, `d2` (same shape; axis 0 is time)."""

    v: np.ndarray
    d1: np.ndarray
    d2: np.ndarray

    @classmethod
    def const(cls, value, n: int) -> Jet:
        v = np.broadcast_to(np.asarray(value, dtype=np.float64), (n, *np.shape(value))).copy()
        return cls(v, np.zeros_like(v), np.zeros_like(v))

    def __add__(self, o):
        o = _lift(o, self)
        return Jet(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.v, -self.d1, -self.d2)

    def __sub__(self, o):
        return self + (-_lift(o, self))

    def __mul__(self, o):
        o = _lift(o, self)
        a, b = _bcast(self, o)
        return Jet(a.v * b.v, a.d1 * b.v + a.v * b.d1, a.d2 * b.v + 2 * a.d1 * b.d1 + a.v * b.d2)

    __rmul__ = __mul__

    def column(self, k: int) -> Jet:
        return Jet(self.v[:, k], self.d1[:, k], self.d2[:, k])


def _lift(o, like: Jet) -> Jet:
    if isinstance(o, Jet):
        return o
    v = np.asarray(o, dtype=np.float64)
    return Jet(v, np.zeros_like(v), np.zeros_like(v))


def _bcast(a: Jet, b: Jet) -> tuple[Jet, Jet]:
    """A scalar-per-sample jet (N,) multiplies a vector jet (N, 3) row by row."""
    if a.v.ndim == 1 and b.v.ndim == 2:
        a = Jet(a.v[:, None], a.d1[:, None], a.d2[:, None])
    elif b.v.ndim == 1 and a.v.ndim == 2:
        b = Jet(b.v[:, None], b.d1[:, None], b.d2[:, None])
    return a, b


def stack(jets: list[Jet]) -> Jet:
    """(N,) jets to one (N, k) jet."""
    return Jet(*(np.column_stack([getattr(j, f) for j in jets]) for f in ("v", "d1", "d2")))


def compose(f: tuple[np.ndarray, np.ndarray, np.ndarray], s: Jet) -> Jet:
    """f(s(t)) from f, f′, f″ evaluated at s(t): d/dt = f′ṡ, d²/dt² = f″ṡ² + f′s̈."""
    f0, f1, f2 = f
    d1, d2 = (s.d1, s.d2) if np.ndim(f0) == 1 else (s.d1[:, None], s.d2[:, None])
    return Jet(f0, f1 * d1, f2 * d1**2 + f1 * d2)


def sin(x: Jet) -> Jet:
    s, c = np.sin(x.v), np.cos(x.v)
    return Jet(s, c * x.d1, c * x.d2 - s * x.d1**2)


def cos(x: Jet) -> Jet:
    s, c = np.sin(x.v), np.cos(x.v)
    return Jet(c, -s * x.d1, -s * x.d2 - c * x.d1**2)


def arctan(x: Jet) -> Jet:
    g = 1.0 / (1.0 + x.v**2)
    return Jet(np.arctan(x.v), g * x.d1, g * x.d2 - 2 * x.v * g**2 * x.d1**2)


def poly_of(p: Polynomial, x: np.ndarray, dx: float = 1.0, order: int = 2) -> tuple[np.ndarray, ...]:
    """p(x), p′(x)·dx, p″(x)·dx², … (dx = dτ/dt for a time-scaled argument)."""
    return tuple(p.deriv(k)(x) * dx**k if k else p(x) for k in range(order + 1))


def smoothstep(t: np.ndarray, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """S((t − t0)/(t1 − t0)) and its derivatives d/dt up to the third (0 outside the ramp)."""
    w = t1 - t0
    tau = np.clip((np.asarray(t, dtype=np.float64) - t0) / w, 0.0, 1.0)
    inside = (tau > 0) & (tau < 1)
    out = list(poly_of(_S, tau, 1.0 / w, order=3))
    for k in range(1, 4):
        out[k] = np.where(inside, out[k], 0.0)
    return out[0], out[1], out[2], out[3]


def smoothstep_integral(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """∫_{−∞}^t S((u − t0)/(t1 − t0)) du: (t1 − t0)·(IS(τ)) inside, (t1 − t0)/2 + (t − t1) after."""
    w = t1 - t0
    t = np.asarray(t, dtype=np.float64)
    tau = np.clip((t - t0) / w, 0.0, 1.0)
    return np.where(t >= t1, 0.5 * w + (t - t1), w * _IS(tau))


def step_jet(t: np.ndarray, t0: float, t1: float) -> Jet:
    s0, s1, s2, _ = smoothstep(t, t0, t1)
    return Jet(s0, s1, s2)
