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

This module holds the method (`Options`, `DoubleIntegration`: prepare → system → solve → solution);
the model's parts are in `linear_model` (the unknowns' layout, blocks, the system), the checks of
fixes and rests in `fix_checks`, the reported parameters in `parameters`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import _core
from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Parameter, Solution
from .fix_checks import TooFewFixesError, check_fixes, detect_rest, first_offset
from .least_squares import Prior, RecursiveLinear, Reduced, UndeterminedError, fold_rows, solve
from .linear_model import (
    AXES,
    GRAVITY,
    LINEAR,
    NAMES,
    OFFSET_C,
    S0,
    SCALE,
    V0,
    Block,
    Estimate,
    Prepared,
    Setup,
    System,
    estimated_mask,
    fix_equations,
    variance_with_blocks,
)
from .parameters import parameters_of, source_of
from .segment_bias import OffsetDrift, SegmentBias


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
        H, y, s, where, velocity_where = fix_equations(fixes, rows_p[:-1], rows_v[:-1], tau[:-1], axes, o.fix_sigma_m,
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
                        estimated_mask(H, prior, setup.unused), list(NAMES), row_axis, is_velocity)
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
                       keep=estimated_mask(H, prior, system.setup.unused),
                       names=system.names + list(block.unknowns.names),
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
        # unknowns' variance comes from `variance_with_blocks`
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
            variance = variance_with_blocks(t, centered, attitude, cov, est.blocks, axes, fixes.t)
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
        params = parameters_of(x, cov, center, keep, prior, fit)
        info = np.ones(len(x))
        info[keep] = fit.information_from_fixes
        for b, sl in zip(est.blocks, est.slices, strict=True):
            u = b.unknowns
            for i, name, unit, what in zip(range(sl.start, sl.stop), u.names, u.units, u.descriptions, strict=True):
                params[name] = Parameter(name, float(x[i]), float(np.sqrt(cov[i, i])), unit, source_of(info[i]),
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

