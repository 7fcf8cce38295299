"""Double integration with the calibration solved from the fixes: the thesis's parallel/double and
free/double scenarios, done as one linear least-squares problem.

Model (navigation frame ENU or the fixes' frame; body frame of the board): with R(t) the attitude
(identity for a parallel board: its axes stay those of the fixes' frame), a(t) the measured specific
force, ō a first offset estimate subtracted before anything is summed (DIGEST error 3), scale σ_j
and residual offset δo_j per body axis,

    p(t) = s0 + v0·τ + ∬ R(σ⊙(a − ō) − σ⊙δo) + g_n·τ²/2,   τ = t − t_0,

rotated into the navigation frame *before* gravity g_n = (0, 0, −9.80665) is removed (DIGEST
error 4). It is linear in (σ, c = σ⊙δo, s0, v0); the Rust core computes the design rows at the fix
times and the path at every sample in one pass each.

Unknowns and priors: σ has a prior N(1, `scale_sigma`) — a level walk cannot determine the vertical
scale, and the report says which scales came from the prior. c, s0 have no prior: the fixes must
determine them. v0 is 0 (± `rest_velocity_sigma`) when the recording starts at rest, otherwise
unknown. When the recording ends at rest (its last second still, or `Options.end_at_rest`), the
velocity at its last sample is 0 (± the same std) — one more equation per axis, which on a parallel
board also lets the offset's drift be estimated. Hence the minimum: fixes at 3 distinct times on
every estimated axis (start position, scale and offset), 4 when the start velocity is unknown.
A board moving smoothly at constant velocity looks still too: say `start_at_rest=False`,
`end_at_rest=False` for a recording cut out of a drive.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from .. import _core
from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Parameter, Solution
from .least_squares import LinearFit, Prior, RecursiveLinear, Reduced, UndeterminedError, fold_rows, solve
from .segment_bias import OffsetDrift, SegmentBias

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


class TooFewFixesError(NavinterpError):
    """A method needs more fixes than it was given; the message says which are missing."""


@dataclass
class Options:
    """Settings of the double-integration methods (units in the names)."""

    scale_sigma: float = 0.05  # prior std of each scale factor (1), ADXL320-class sensitivity spread
    fix_sigma_m: float = 0.05  # std of a fix that gives none (m)
    fix_velocity_sigma_m_s: float = 0.02  # std of a fix velocity that gives none (m/s)
    start_at_rest: bool | None = None  # None: detected from the first second of data
    end_at_rest: bool | None = None  # v = 0 at the last sample; None: detected from the last second
    rest_velocity_sigma_m_s: float = 0.01  # std of v0 (and of the end's velocity) at rest (m/s)
    # v = 0 where the board rests: True, False, or "auto" = when the recording shows walking steps
    # (a smooth trolley or car would look at rest to the accelerometer while it rolls)
    zero_velocity: bool | str = "auto"
    zero_velocity_sigma_m_s: float = 0.02  # std of those zero-velocity pseudo-fixes (m/s)
    # rests by the accelerometer alone, so that turning round on the spot counts: True, False, or
    # "auto" = when walking (a walker's steady accelerometer means standing, however the board turns)
    zero_velocity_while_turning: bool | str = "auto"
    # a navigation-frame acceleration bias (constant and rate) per moving segment between rests
    # (the attitude's tilt error leaks gravity; the rests' zero velocity and fixes make it observable):
    # True, False, or "auto" = whenever zero velocity is stated at two or more rests
    segment_bias: bool | str = "auto"
    segment_bias_sigma_m_s2: float = 0.34  # prior std: g · 2°, a 2° tilt error (its rate: that over the segment)
    # a linear drift of the acceleration offset over the whole recording (bias instability): True,
    # False, or "auto" = on a parallel board whose fix equations (positions, velocities) outnumber
    # its unknowns without a prior by two or more on every axis
    offset_drift: bool | str = "auto"
    offset_drift_sigma_m_s2: float = 0.03  # prior std of the drift over the recording (m/s², 3 mg)
    accel_noise_density: float = 2.5e-3  # (m/s²)/√Hz, white noise for the path's σ between fixes (ADXL320: 250 µg/√Hz)


def detect_rest(recording: Recording, seconds: float = 1.0, at: str = "start") -> bool:
    """True when the first (`at="start"`) or last (`at="end"`) `seconds` look static: the
    accelerometer norm varies by less than 0.6 m/s² and (if there is a gyro) the angular rate
    varies by less than 0.02 rad/s (std per axis; the rate itself may carry an uncalibrated offset).
    A board moving smoothly at constant velocity looks the same: `Options.start_at_rest` and
    `end_at_rest` say otherwise."""
    t = recording.t
    if at == "start":
        part = slice(0, max(2, int(np.searchsorted(t, t[0] + seconds))))
    elif at == "end":
        part = slice(min(len(t) - 2, int(np.searchsorted(t, t[-1] - seconds, side="right"))), len(t))
    else:
        raise ValueError(f"at must be 'start' or 'end', got {at!r}")
    a = recording["accelerometer"].data[part]
    still = np.ptp(np.linalg.norm(a, axis=1)) < 0.6
    if "gyroscope" in recording:
        still &= bool(np.all(recording["gyroscope"].data[part].std(axis=0) < 0.02))
    return bool(still)


def first_offset(accel: np.ndarray, attitude: np.ndarray | None) -> np.ndarray:
    """A first estimate of the accelerometer offset (body, m/s²): the mean measured specific force
    minus the mean of gravity seen in the body frame, i.e. assuming the mean acceleration over the
    recording is small. Only centers the sums; the fit finds the rest."""
    up = -GRAVITY
    if attitude is None:
        return accel.mean(axis=0) - up
    # up seen in the body frame: Cᵀ·e_z, the last row of C(q) (q = w, x, y, z; body → navigation)
    w, x, y, z = (attitude[:, i] for i in range(4))
    n2 = w * w + x * x + y * y + z * z
    body_up = np.column_stack([2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]) / n2[:, None]
    return accel.mean(axis=0) - up[2] * body_up.mean(axis=0)


def check_fixes(fixes: Fixes, recording: Recording, needed: int, method: str, why: str) -> list[int]:
    """The navigation axes the fixes constrain; errors naming what is missing."""
    t0, t1 = recording.t[0], recording.t[-1]
    out = fixes.outside(t0, t1)
    if out.size:
        times = ", ".join(f"{fixes.t[i]:.3f} s" for i in out[:5])
        raise NavinterpError(f"{method}: {out.size} fixes lie outside the recording ({t0:.3f} .. {t1:.3f} s): "
                             f"{times}{' …' if out.size > 5 else ''}; drop them or choose fixes inside it")
    axes = []
    for a, name in enumerate(AXES):
        known = np.isfinite(fixes.position[:, a])
        if not known.any():
            continue
        distinct = np.unique(fixes.t[known])
        if len(distinct) < needed:
            have = ", ".join(f"{v:g} s" for v in distinct)
            raise TooFewFixesError(
                f"{method} needs fixes at {needed} or more distinct times on every axis it estimates ({why}); "
                f"axis {name} has {len(distinct)} ({have}): add {needed - len(distinct)} more, e.g. a point passed "
                f"at a known time between them")
        axes.append(a)
    if not axes:
        raise TooFewFixesError(f"{method}: no fix gives any coordinate")
    return axes


def _equations(fixes: Fixes, rows_p: np.ndarray, rows_v: np.ndarray, tau: np.ndarray, axes: list[int],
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


class DoubleIntegration:
    """Parallel board (`attitude=None`) or free-moving board (attitude per sample) double
    integration with the calibration solved from the fixes."""

    def __init__(self, name: str, options: Options | None = None):
        self.name = name
        self.options = options or Options()

    def prepare(self, recording: Recording, fixes: Fixes) -> Prepared:
        """The checks and detections that do not depend on the attitude (an iterating caller such as
        free-strapdown computes them once)."""
        if "accelerometer" not in recording:
            raise NavinterpError(f"{self.name} needs an accelerometer channel; the recording has "
                                 f"{sorted(recording.channels)}")
        acc = recording["accelerometer"]
        if acc.unit != "m/s^2":
            raise NavinterpError(f"{self.name} needs the accelerometer in m/s^2, got {acc.unit}")
        o = self.options
        at_rest = detect_rest(recording) if o.start_at_rest is None else bool(o.start_at_rest)
        end_at_rest = detect_rest(recording, at="end") if o.end_at_rest is None else bool(o.end_at_rest)
        needed = 3 if at_rest else 4
        why = ("unknowns per axis: start position, scale, offset; start velocity 0 as the recording starts at rest"
               if at_rest else "unknowns per axis: start position, start velocity, scale, offset")
        axes = check_fixes(fixes, recording, needed, self.name, why)
        still = None
        use, turning = self._zero_velocity_mode(recording)
        if use:
            from .stillness import still_intervals, zero_velocity_times

            intervals = still_intervals(recording, gyro_std_rad_s=None) if turning else still_intervals(recording)
            still = (intervals, zero_velocity_times(intervals))
        return Prepared(np.ascontiguousarray(recording.t), np.asarray(acc.data, dtype=float), axes, at_rest,
                        end_at_rest, still)

    def _setup(self, prepared: Prepared, attitude: np.ndarray | None, center: np.ndarray | None = None) -> Setup:
        if attitude is not None:
            attitude = np.ascontiguousarray(attitude, dtype=float)
            if attitude.shape != (len(prepared.t), 4):
                raise NavinterpError(f"attitude must have shape ({len(prepared.t)}, 4), got {attitude.shape}")
        if center is None:
            center = first_offset(prepared.accel, attitude)
        centered = np.ascontiguousarray(prepared.accel - center)
        o = self.options
        mean = np.zeros(12)
        mean[SCALE] = 1.0
        sigma = np.full(12, np.inf)
        sigma[SCALE] = o.scale_sigma
        if prepared.at_rest:
            sigma[V0] = o.rest_velocity_sigma_m_s
        # navigation axes no fix constrains are not estimated (their s0, v0 columns are zero)
        axes = prepared.axes
        unused = [S0.start + a for a in range(3) if a not in axes] + [V0.start + a for a in range(3) if a not in axes]
        return Setup(prepared, attitude, center, centered, Prior(mean, sigma), unused)

    def system(self, recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None,
               extra: tuple[Block, ...] = (), prepared: Prepared | None = None,
               center: np.ndarray | None = None) -> System:
        """All equations: the fixes (positions, then velocities), the end's rest, the zero-velocity
        pseudo-fixes; with each row's time. Blocks of further unknowns (the segment biases, a
        caller's `extra`) add their columns after the 12 of the model and extend its prior; a block's
        own equations (the compass's) come last. `center`: the first offset estimate to center the
        sums on (body, m/s²; default `first_offset`); an iterating caller keeps one, so that c means
        the same throughout (the fit itself does not depend on it)."""
        prepared = prepared or self.prepare(recording, fixes)
        setup = self._setup(prepared, attitude, center)
        t, centered, attitude, axes = prepared.t, setup.centered, setup.attitude, prepared.axes
        prior = setup.prior
        o = self.options
        # one pass over the recording for every row: the fixes, the end, the zero-velocity times
        zero_t = prepared.still[1] if prepared.still is not None else np.zeros(0)
        times = np.concatenate([fixes.t, [t[-1]], zero_t])
        order = np.argsort(times, kind="stable")
        rows = _core.double_integration_rows(t, centered, attitude, np.ascontiguousarray(times[order]))
        rows_p, rows_v, tau = (np.empty_like(x) for x in rows)
        for x, sorted_x in zip((rows_p, rows_v, tau), rows, strict=True):
            x[order] = sorted_x
        n_fix = len(fixes) + 1  # with the end
        zero_rows = (rows_v[n_fix:], tau[n_fix:])
        rows_p, rows_v, tau = rows_p[:n_fix], rows_v[:n_fix], tau[:n_fix]
        H, y, s, where, velocity_where = _equations(fixes, rows_p[:-1], rows_v[:-1], tau[:-1], axes, o.fix_sigma_m,
                                                    o.fix_velocity_sigma_m_s)
        row_t = np.array([fixes.t[k] for k, _ in where + velocity_where])
        row_axis = np.array([a for _, a in where + velocity_where], dtype=int)
        if prepared.end_at_rest:  # v(t_end) = 0: velocity rows −g·τ, as a zero-velocity pseudo-fix
            H = np.vstack([H, rows_v[-1, axes]])
            y = np.concatenate([y, -GRAVITY[axes] * tau[-1]])
            s = np.concatenate([s, np.full(len(axes), o.rest_velocity_sigma_m_s)])
            row_t = np.concatenate([row_t, np.full(len(axes), t[-1])])
            row_axis = np.concatenate([row_axis, axes])
        is_velocity = np.arange(len(y)) >= len(where)
        zupt, blocks = None, []
        if prepared.still is not None:
            H, y, s, zt, zupt = self._zero_velocity(prepared, zero_rows, H, y, s)
            row_t = np.concatenate([row_t, zt])
            row_axis = np.concatenate([row_axis, np.tile(axes, len(zt) // len(axes))])
            is_velocity = np.concatenate([is_velocity, np.ones(len(zt), bool)])
            rests = zupt[0]
            if (o.segment_bias == "auto" and len(rests) >= 2) or o.segment_bias is True:
                seg = SegmentBias.between(rests)
                seg = SegmentBias(seg.segments, tuple(a for a in seg.axes if a in axes), seg.order)
                if len(seg):
                    blocks.append(Block(seg, np.zeros(len(seg)), seg.prior_sigma(o.segment_bias_sigma_m_s2)))
        n_fix_rows = len(where) + len(velocity_where) + (len(axes) if prepared.end_at_rest else 0)
        if self._drift(attitude, setup, row_axis[:n_fix_rows], blocks):
            drift = OffsetDrift.over(t[0], t[-1], tuple(axes))
            blocks.append(Block(drift, np.zeros(len(drift)), drift.prior_sigma(o.offset_drift_sigma_m_s2)))
        blocks.extend(extra)
        system = System(setup, H, y, s, row_t, where, velocity_where, zupt, (), prior,
                        _estimated(H, prior, setup.unused), list(NAMES), row_axis, is_velocity)
        for b in blocks:
            system = self.extended(system, b)
        return system

    def extended(self, system: System, block: Block) -> System:
        """`system` with one more block of unknowns after its own: its columns in the model rows
        and its own equations (the compass's) as rows of their own. The same system as one built
        with the block among the blocks, without another pass over the recording (an iterating
        caller's linearisation at the attitude its cost was had for)."""
        n, p_old = system.n_model, system.H.shape[1]
        p = len(block.unknowns.names)
        H = np.zeros((len(system.y), p_old + p))
        H[:, :p_old] = system.H
        H[:n, p_old:] = block.unknowns.columns(system.row_t[:n], system.row_axis, system.is_velocity)
        y, s, row_t, folded = system.y, system.s, system.row_t, system.folded
        if hasattr(block.unknowns, "equations"):  # its own equations, zero in every other column
            A, yb, sb, tb = block.unknowns.equations()
            if len(yb) > 2 * (p + 1):
                # many (a compass at 2 Hz): their weighted triangle instead, the same cost for any x
                # (its last row holds the misfit no x removes); times: the last equation's
                A, yb = fold_rows(A / sb[:, None], yb / sb)
                folded += len(sb) - len(yb)
                sb, tb = np.ones(len(yb)), np.full(len(yb), tb.max())
            rows = np.zeros((len(yb), p_old + p))
            rows[:, p_old:] = A
            H, y, s, row_t = np.vstack([H, rows]), np.concatenate([y, yb]), np.concatenate([s, sb]), \
                np.concatenate([row_t, tb])
        prior = Prior(np.concatenate([system.prior.mean, block.mean]),
                      np.concatenate([system.prior.sigma, block.sigma]))
        return replace(system, H=H, y=y, s=s, row_t=row_t, blocks=(*system.blocks, block), prior=prior,
                       keep=_estimated(H, prior, system.setup.unused), names=system.names + list(block.unknowns.names),
                       folded=folded, reduced=None)

    def solve(self, system: System, prior: Prior | None = None, check: bool = True,
              covariance: bool = True) -> Estimate:
        """The least-squares solution of a `system`, optionally with another prior (a damped
        Levenberg–Marquardt trial); `check=False` skips the geometry check a caller has had done,
        `covariance=False` the covariance (NaN then: x and the cost only, for an iterating caller)."""
        prior = prior or system.prior
        keep = system.keep
        names = [n for n, k in zip(system.names, keep, strict=True) if k]
        H = system.H[:, keep]
        if system.reduced is None:
            system.reduced = Reduced.of(H / system.s[:, None], system.y / system.s)
        try:
            fit = solve(H, system.y, system.s, Prior(prior.mean[keep], prior.sigma[keep]), names, check=check,
                        reduced=system.reduced, covariance=covariance)
        except UndeterminedError as e:
            raise TooFewFixesError(f"{self.name}: {e}") from None
        if system.folded:  # the degrees of freedom count equations, not the rows they were folded into
            fit = replace(fit, dof=fit.dof + system.folded)
        p = len(system.names)
        x = np.zeros(p)
        x[keep] = fit.x
        cov = np.zeros((p, p))
        cov[np.ix_(keep, keep)] = fit.covariance
        return Estimate(system.setup, x, cov, fit, keep, prior, system.where, system.zupt, system.blocks,
                        system.names, system.velocity_where)

    def estimate(self, recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None,
                 extra: tuple[Block, ...] = (), prepared: Prepared | None = None) -> Estimate:
        """The least-squares solution without the per-sample path (what an iterating caller needs)."""
        return self.solve(self.system(recording, fixes, attitude, extra, prepared))

    def fit(self, recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None,
            extra: tuple[Block, ...] = ()) -> Solution:
        """The path, its σ and the calibration with standard errors from the fixes: `attitude` (N, 4;
        w, x, y, z, body → navigation frame) for a free-moving board, None for a parallel one;
        `extra`: further unknowns (blocks) beside the 12 of the model."""
        return self.solution(recording, fixes, self.estimate(recording, fixes, attitude, extra))

    def solution(self, recording: Recording, fixes: Fixes, est: Estimate) -> Solution:
        """The path, its σ and the parameters of an `estimate`."""
        sol = self._solution(recording, fixes, est)
        if est.zupt is not None:
            intervals, n = est.zupt
            spans = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b in intervals[:8]) or "none"
            why = "; the recording shows walking steps" if self.options.zero_velocity == "auto" else ""
            sol.notes.append(f"zero velocity stated at {n} times in {len(intervals)} still periods ({spans}){why}")
            sol.metadata["still_intervals"] = intervals
        for b in est.blocks:
            if isinstance(b.unknowns, OffsetDrift):
                sol.notes.append("acceleration offset drift (linear over the recording) estimated: the fix equations "
                                 "outnumber the other unknowns")
            elif isinstance(b.unknowns, SegmentBias):
                sol.notes.append(f"navigation-frame acceleration bias estimated on {len(b.unknowns.segments)} moving "
                                 "segments between rests (absorbs the attitude's gravity leak)")
        return sol

    def _solution(self, recording, fixes, est: Estimate) -> Solution:
        setup = est.setup
        t, centered, attitude, center = setup.prepared.t, setup.centered, setup.attitude, setup.center
        axes, at_rest, end_at_rest = setup.prepared.axes, setup.prepared.at_rest, setup.prepared.end_at_rest
        x, cov, fit, keep, prior, where = est.x, est.covariance, est.fit, est.keep, est.prior, est.where
        # σ changes slowly: propagate it at about 25 Hz and interpolate (the quadratic form is most of the
        # cost). With blocks, the kernel gives the white-noise term alone (a zero covariance) and the
        # unknowns' variance comes from `_variance_with_blocks`
        rate = (len(t) - 1) / (t[-1] - t[0])
        stride = max(1, int(rate / 25.0))
        cov12 = np.zeros((12, 12)) if est.blocks else np.ascontiguousarray(cov[LINEAR, LINEAR])
        pos, vel, sig = _core.double_integration_path(t, centered, attitude, x[LINEAR].tolist(), cov12,
                                                      GRAVITY.tolist(), stride, np.ascontiguousarray(fixes.t),
                                                      self.options.accel_noise_density)
        pos, vel, sig = pos.T, vel.T, sig.T  # (N, 3) views, each axis contiguous
        if est.blocks:
            for b, sl in zip(est.blocks, est.slices, strict=True):
                b.unknowns.add_to(t, x[sl], pos, vel)
            variance = _variance_with_blocks(t, centered, attitude, cov, est.blocks, axes, fixes.t)
            for a in axes:  # per axis: each a contiguous row of the kernel's (3, N) output
                sig[:, a] = np.sqrt(variance[a] + sig[:, a] ** 2)
        for a in range(3):
            if a not in axes:
                pos[:, a] = vel[:, a] = sig[:, a] = np.nan
        residuals = np.full((len(fixes), 3), np.nan)
        for (k, a), r in zip(where, fit.residuals[:len(where)], strict=True):
            residuals[k, a] = r
        velocity_residuals = None
        if est.velocity_where:
            velocity_residuals = np.full((len(fixes), 3), np.nan)
            rows = fit.residuals[len(where):len(where) + len(est.velocity_where)]
            for (k, a), r in zip(est.velocity_where, rows, strict=True):
                velocity_residuals[k, a] = r
        params = _parameters(x, cov, center, keep, prior, fit)
        info = np.ones(len(x))
        info[keep] = fit.information_from_fixes
        for b, sl in zip(est.blocks, est.slices, strict=True):
            u = b.unknowns
            for i, name, unit, what in zip(range(sl.start, sl.stop), u.names, u.units, u.descriptions, strict=True):
                params[name] = Parameter(name, float(x[i]), float(np.sqrt(cov[i, i])), unit, _source(info[i]),
                                         float(prior.mean[i]), float(prior.sigma[i]), float(info[i]), what)
        notes = []
        from_prior = [p.name for p in params.values() if p.source == "prior"]
        if from_prior:
            notes.append("not determined by the fixes, taken from the prior (nominal value): " + ", ".join(from_prior))
        notes.append("start at rest: v0 = 0" if at_rest else "start velocity estimated")
        if end_at_rest:
            notes.append(f"the recording ends at rest (its last second is still): v = 0 at {t[-1]:.3f} s "
                         f"(± {self.options.rest_velocity_sigma_m_s:g} m/s; Options.end_at_rest=False if it "
                         "ends rolling at constant speed)")
        missing = [AXES[a] for a in range(3) if a not in axes]
        if missing:
            notes.append(f"axes without any fix coordinate are not estimated (NaN): {', '.join(missing)}")
        metadata = {"chi2": fit.chi2, "dof": fit.dof, "center_m_s2": center.tolist(), "x": x.tolist(),
                    "start_at_rest": at_rest, "end_at_rest": end_at_rest}
        if velocity_residuals is not None:
            notes.append(f"fix velocities used: {len(est.velocity_where)} equations "
                         f"(largest residual {np.nanmax(np.abs(velocity_residuals)):.3g} m/s)")
            metadata["velocity_residuals"] = velocity_residuals
        return Solution(method=self.name, t=recording.t, position=pos, velocity=vel, position_sigma=sig,
                        fixes=fixes, residuals=residuals, parameters=params, covariance=cov,
                        parameter_names=tuple(est.names), attitude=attitude, frame_name=fixes.frame_name, notes=notes,
                        metadata=metadata)

    def _drift(self, attitude, setup: Setup, row_axis: np.ndarray, blocks) -> bool:
        """Whether to estimate the offset's drift (see `Options.offset_drift`); `row_axis`: the axis
        of each fix equation (positions, velocities, the end's rest)."""
        o = self.options
        if o.offset_drift != "auto":
            return bool(o.offset_drift)
        if attitude is not None or blocks:
            return False
        for a in setup.prepared.axes:
            free = sum(not setup.prior.has[g.start + a] for g in (OFFSET_C, S0, V0))  # c, s0, v0 of the axis
            if int(np.sum(row_axis == a)) < free + 2:
                return False
        return True

    def _zero_velocity_mode(self, recording) -> tuple[bool, bool]:
        from .stillness import walking

        o = self.options
        walks = False  # asked only where an option is "auto"
        if "auto" in (o.zero_velocity, o.zero_velocity_while_turning):
            walks = walking(recording)
        use = walks if o.zero_velocity == "auto" else bool(o.zero_velocity)
        turning = walks if o.zero_velocity_while_turning == "auto" else bool(o.zero_velocity_while_turning)
        return use, turning

    def _zero_velocity(self, prepared: Prepared, rows, H, y, s):
        """Append v = 0 equations (velocity rows = −g·τ) at times inside still periods; `rows`:
        the velocity rows and τ at those times."""
        assert prepared.still is not None  # called where there are still periods
        intervals, times = prepared.still
        if not len(times):
            return H, y, s, np.zeros(0), (intervals, 0)
        axes = prepared.axes
        rows_v, tau = rows
        Hz = rows_v[:, axes].reshape(-1, 12)
        yz = (-GRAVITY[axes][None, :] * tau[:, None]).ravel()
        sz = np.full(len(yz), self.options.zero_velocity_sigma_m_s)
        zt = np.repeat(times, len(axes))
        return (np.vstack([H, Hz]), np.concatenate([y, yz]), np.concatenate([s, sz]), zt,
                (intervals, len(times)))

    def ongoing(self, recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None,
                forgetting: float = 1.0) -> list[dict]:
        """The calibration refreshed at every fix (the thesis's "ongoing calibration", 7.3): for each
        fix in time order, the estimate from the fixes up to it (None until they determine it), with
        a forgetting factor for old fixes. Zero-velocity pseudo-fixes enter at their own times."""
        system = self.system(recording, fixes, attitude)
        H, y, s, row_t, prior, keep = system.H, system.y, system.s, system.row_t, system.prior, system.keep
        names = [n for n, k in zip(system.names, keep, strict=True) if k]
        rls = RecursiveLinear(Prior(prior.mean[keep], prior.sigma[keep]), names, forgetting)
        order = np.argsort(row_t, kind="stable")
        history: list[dict[str, Any]] = []
        done = 0
        for k in range(len(fixes)):
            upto = int(np.searchsorted(row_t[order], fixes.t[k], side="right"))
            if upto > done:
                rows = order[done:upto]
                rls.update(H[np.ix_(rows, keep)], y[rows], s[rows])
                done = upto
            est = rls.estimate()
            entry: dict[str, Any] = {"t": float(fixes.t[k]), "x": None, "covariance": None, "names": names}
            if est is not None:
                entry["x"], entry["covariance"] = est
            history.append(entry)
        if done < len(order):  # pseudo-fixes after the last fix
            rls.update(H[np.ix_(order[done:], keep)], y[order[done:]], s[order[done:]])
            est = rls.estimate()
            if est is not None:
                history.append({"t": float(row_t[order[-1]]), "x": est[0], "covariance": est[1], "names": names})
        return history


def parameter_history(history: list[dict], center: np.ndarray) -> dict:
    """The accelerometer scale factors and offsets (with σ) after each fix of `ongoing`, in the
    form the report plots ("estimated sensor errors over time"); offset = centering + c/σ."""
    out: dict[str, Any] = {"t": [], "values": {}, "sigmas": {}}
    for entry in history:
        if entry["x"] is None:
            continue
        names, x, cov = entry["names"], entry["x"], entry["covariance"]
        out["t"].append(entry["t"])
        for j, a in enumerate(AXES):
            if f"scale_{a}" not in names:
                continue
            i = names.index(f"scale_{a}")
            out["values"].setdefault(f"scale_{a}", []).append(float(x[i]))
            out["sigmas"].setdefault(f"scale_{a}", []).append(float(np.sqrt(cov[i, i])))
            if f"c_{a}" in names:
                k = names.index(f"c_{a}")
                g = np.array([-x[k] / x[i] ** 2, 1.0 / x[i]])
                sub = cov[np.ix_([i, k], [i, k])]
                out["values"].setdefault(f"offset_{a}", []).append(float(center[j] + x[k] / x[i]))
                out["sigmas"].setdefault(f"offset_{a}", []).append(float(np.sqrt(g @ sub @ g)))
    return out


def _variance_with_blocks(t, centered, attitude, cov, blocks: tuple[Block, ...], axes, fix_times) -> np.ndarray:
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


def _estimated(H: np.ndarray, prior: Prior, unused: list[int]) -> np.ndarray:
    """Which unknowns are estimated: not on an axis without fixes, and either seen by some fix
    equation or held by a prior (a parallel board's c_y does not enter x-only fixes at all)."""
    seen = np.any(H != 0, axis=0) | prior.has
    return np.array([seen[i] and i not in unused for i in range(H.shape[1])])


def _parameters(x, cov, center, keep, prior, fit) -> dict[str, Parameter]:
    info = np.ones(len(x))
    info[keep] = fit.information_from_fixes
    out = {}
    for j, a in enumerate(AXES):
        i_s, i_c, i_p, i_v = (g.start + j for g in (SCALE, OFFSET_C, S0, V0))
        src = _source(info[i_s])
        out[f"scale_{a}"] = Parameter(f"scale_{a}", x[i_s], float(np.sqrt(cov[i_s, i_s])), "1", src, 1.0,
                                      float(prior.sigma[i_s]), float(info[i_s]),
                                      f"accelerometer scale factor, body {a}")
        if keep[i_c]:
            # offset o = ō + c/σ; its variance by the delta method
            s, c = x[i_s], x[i_c]
            g = np.array([-c / s**2, 1.0 / s])
            sub = cov[np.ix_([i_s, i_c], [i_s, i_c])]
            out[f"offset_{a}"] = Parameter(f"offset_{a}", float(center[j] + c / s), float(np.sqrt(g @ sub @ g)),
                                           "m/s^2", "fixes", description=f"accelerometer offset, body {a}")
        if keep[i_p]:
            out[f"s0_{a}"] = Parameter(f"s0_{a}", x[i_p], float(np.sqrt(cov[i_p, i_p])), "m", "fixes",
                                       description=f"start position, {a}")
        if keep[i_v]:
            held = bool(np.isfinite(prior.sigma[i_v]))  # by the rest prior
            out[f"v0_{a}"] = Parameter(f"v0_{a}", x[i_v], float(np.sqrt(cov[i_v, i_v])), "m/s",
                                       _source(info[i_v]) if held else "fixes", 0.0 if held else None,
                                       float(prior.sigma[i_v]) if held else None, float(info[i_v]),
                                       f"start velocity, {a}")
    return out


def _source(info: float) -> str:
    if info >= 0.9:
        return "fixes"
    if info <= 0.5:
        return "prior"
    return "fixes+prior"
