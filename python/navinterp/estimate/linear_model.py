"""The linear double-integration model's parts (`double_integration`): the layout of its 12
unknowns (accelerometer scale σ and c = σ⊙δo per body axis, start position s0 and velocity v0 per
navigation axis), the further unknowns a method adds as blocks (segment biases, attitude errors),
the prepared inputs, the system of fix equations and its estimate, and the path's σ with blocks."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .. import _core
from ..model import Fixes
from .least_squares import LinearFit, Prior, Reduced

GRAVITY = np.array([0.0, 0.0, -9.80665])  # m/s², ENU (z up)
AXES = ("x", "y", "z")
NAMES = tuple([f"scale_{a}" for a in AXES] + [f"c_{a}" for a in AXES] + [f"s0_{a}" for a in AXES]
              + [f"v0_{a}" for a in AXES])
# where each group of the 12 linear unknowns sits in x (one entry per axis x, y, z): the accelerometer
# scale σ and c = σ⊙δo (body axes), the start position s0 and start velocity v0 (navigation axes)
SCALE, OFFSET_C, S0, V0 = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)
LINEAR = slice(0, 12)  # the 12 together; further unknowns (segment biases, attitude errors) follow


class Unknowns(Protocol):
    """Further unknowns of the linear model (segment biases, attitude errors): their names, units
    and descriptions; their design columns at equation rows; their contribution to a path."""

    @property
    def names(self) -> list[str]: ...
    @property
    def units(self) -> list[str]: ...
    @property
    def descriptions(self) -> list[str]: ...

    def columns(self, t: np.ndarray, axis: np.ndarray, velocity: np.ndarray) -> np.ndarray: ...

    # the position columns on every navigation axis at sorted times t: (3, len(t), len(names))
    def position_columns(self, t: np.ndarray) -> np.ndarray: ...

    def add_to(self, t: np.ndarray, x: np.ndarray, position: np.ndarray, velocity: np.ndarray) -> None: ...

    # optionally, equations of their own: equations() -> (A (rows, len(names)), y, sigma, times)


@dataclass
class Block:
    """A block of further unknowns with its Gaussian prior (mean, std per unknown)."""

    unknowns: Unknowns
    mean: np.ndarray
    sigma: np.ndarray


@dataclass
class Prepared:
    """What the model takes from a recording and its fixes before any attitude: times (s), the raw
    specific force (body, m/s²), the navigation axes the fixes constrain, the rests at the ends, and
    the still periods with their zero-velocity times (None when zero velocity is not used)."""

    t: np.ndarray
    accel: np.ndarray
    axes: list[int]
    at_rest: bool
    end_at_rest: bool
    still: tuple | None


@dataclass
class Setup:
    """The model for one attitude (None: a parallel board): the first offset estimate (body, m/s²)
    and the specific force centered on it, the prior of the 12 unknowns, those not estimated."""

    prepared: Prepared
    attitude: np.ndarray | None
    center: np.ndarray
    centered: np.ndarray
    prior: Prior
    unused: list[int]


@dataclass
class System:
    """The equations H·x = y (σ s) of one attitude, each row's time, where the fix rows came from,
    the blocks of further unknowns, the prior, which unknowns are estimated and all their names."""

    setup: Setup
    H: np.ndarray
    y: np.ndarray
    s: np.ndarray
    row_t: np.ndarray
    where: list
    velocity_where: list
    zupt: tuple | None
    blocks: tuple[Block, ...]
    prior: Prior
    keep: np.ndarray
    names: list[str]
    row_axis: np.ndarray  # the model rows' navigation axis (0 x … 2 z) …
    is_velocity: np.ndarray  # … and kind (velocity, else position): what a block's columns depend on
    folded: int = 0  # a block's equations folded into their triangle: rows fewer than equations
    reduced: Reduced | None = None  # the equations' triangle, once solved (re-solving with other priors)

    @property
    def n_model(self) -> int:
        """Rows of the model's equations (the fixes, the end, zero velocity); the blocks' own follow."""
        return len(self.row_axis)


@dataclass
class Estimate:
    """A least-squares solution of the double-integration model before the path is computed."""

    setup: Setup
    x: np.ndarray
    covariance: np.ndarray
    fit: LinearFit
    keep: np.ndarray
    prior: Prior
    where: list
    zupt: tuple | None
    blocks: tuple[Block, ...]
    names: list[str]
    velocity_where: list = field(default_factory=list)  # (fix, axis) of the fix-velocity rows

    @property
    def slices(self) -> list[slice]:
        """Where each block's unknowns sit in x."""
        out, start = [], 12
        for b in self.blocks:
            out.append(slice(start, start + len(b.unknowns.names)))
            start = out[-1].stop
        return out



def fix_equations(fixes: Fixes, rows_p: np.ndarray, rows_v: np.ndarray, tau: np.ndarray, axes: list[int],
               fix_sigma: float, velocity_sigma: float):
    """Stack the fix equations: per fix and known axis P·x = fix − g·τ²/2; then, where a fix states
    a velocity (a trolley stopped at the mark: 0), V·x = v − g·τ. Returns the rows and where each
    came from: (fix, axis) of the position rows, then of the velocity rows."""
    H, y, s, where, velocity_where = [], [], [], [], []
    for k in range(len(fixes)):
        for a in axes:
            v = fixes.position[k, a]
            if np.isfinite(v):
                H.append(rows_p[k, a])
                y.append(v - GRAVITY[a] * tau[k] ** 2 / 2)
                sig = fixes.sigma[k, a]
                s.append(sig if np.isfinite(sig) else fix_sigma)
                where.append((k, a))
    if fixes.velocity is not None:
        vs = fixes.velocity_sigma if fixes.velocity_sigma is not None else np.full_like(fixes.velocity, np.nan)
        for k in range(len(fixes)):
            for a in axes:
                v = fixes.velocity[k, a]
                if np.isfinite(v):
                    H.append(rows_v[k, a])
                    y.append(v - GRAVITY[a] * tau[k])
                    s.append(vs[k, a] if np.isfinite(vs[k, a]) else velocity_sigma)
                    velocity_where.append((k, a))
    return np.array(H), np.array(y), np.array(s), where, velocity_where


def variance_with_blocks(t, centered, attitude, cov, blocks: tuple[Block, ...], axes, fix_times) -> np.ndarray:
    """The position variance (3, N) of all the unknowns, the model's 12 and the blocks', with their
    covariances (the blocks' often negative: a fix constrains the sum). Evaluated at about 5 Hz (at
    most ~20 000 points) and at the fixes and the samples before them, where σ dips, all on the one
    grid — each point a positive semi-definite quadratic form, so the linear interpolation between
    them stays ≥ 0 (the parts on grids of their own made σ 0 beside fixes). The blocks' columns cost
    points × unknowns; between the fixes the variance changes over seconds."""
    rate = (len(t) - 1) / (t[-1] - t[0]) if t[-1] > t[0] else 1.0
    stride = max(1, int(rate / 5.0), -(-len(t) // 20000))
    at_fixes = np.searchsorted(t, np.asarray(fix_times, dtype=float)).clip(0, len(t) - 1)
    idx = np.unique(np.concatenate([np.arange(0, len(t), stride), [len(t) - 1], at_fixes, (at_fixes - 1).clip(0)]))
    te = np.ascontiguousarray(t[idx])
    rows_p, _, _ = _core.double_integration_rows(t, centered, attitude, te)  # (M, 3, 12)
    out = np.zeros((3, len(t)))
    rest = slice(LINEAR.stop, None)
    c12, c12s, css = cov[LINEAR, LINEAR], cov[LINEAR, rest], cov[rest, rest]
    # every axis's columns in one call per block (a block may integrate the whole recording per call)
    S = np.zeros((3, len(te), css.shape[0]))
    start = 0
    for b in blocks:
        p = len(b.unknowns.names)
        S[:, :, start:start + p] = b.unknowns.position_columns(te)
        start += p
    for a in axes:
        R, B = rows_p[:, a, :], S[a]
        var = (np.einsum("ij,ij->i", R @ c12, R) + 2.0 * np.einsum("ij,ij->i", R @ c12s, B)
               + np.einsum("ij,ij->i", B @ css, B))
        out[a] = np.interp(t, te, np.maximum(var, 0.0))  # ≥ 0 but for rounding
    return out


def estimated_mask(H: np.ndarray, prior: Prior, unused: list[int]) -> np.ndarray:
    """Which unknowns are estimated: not on an axis without fixes, and either seen by some fix
    equation or held by a prior (a parallel board's c_y does not enter x-only fixes at all)."""
    seen = np.any(H != 0, axis=0) | prior.has
    return np.array([seen[i] and i not in unused for i in range(H.shape[1])])

