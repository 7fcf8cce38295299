"""Free-moving board, strapdown: the attitude from the gyro integrated once, its errors solved from
the fixes together with the accelerometer calibration (Gauss–Newton over the linear model).

Why not the attitude filter's output: the filter pulls the tilt towards the accelerometer, which
during motion points along gravity *plus* the acceleration — a walker's centripetal and step
accelerations tilt it by a degree or more, in a way no simple model describes. The gyro
integrated once has errors that follow the gyro's own errors exactly (offset, scale,
misalignment) from an initial attitude error (`attitude_errors`), and the fixes then determine
them: each degree of tilt moves the path by g·θ·t²/2.

Each iteration: integrate the corrected gyro from the corrected initial attitude (RK4 strapdown
in the Rust core), linearise the position in the attitude errors around it, solve the linear
double-integration model with those columns added (fixes, zero velocity at rests, priors), apply
the corrections. It stops when the corrections are below `tolerance_rad` (as an angle over the
recording) and reports the totals with their standard errors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.spatial.transform import Rotation

from .. import _core
from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Parameter, Solution
from .attitude_errors import (
    GYRO_OFFSET,
    GYRO_TERMS_START,
    PSI0,
    AttitudeErrors,
    Compass,
    gyro_calibration,
    gyro_terms,
    offset_knots,
    rotate,
)
from .double_integration import DoubleIntegration, Options
from .least_squares import Prior
from .linear_model import OFFSET_C, SCALE, Block, Estimate, System
from .segment_bias import AccelerationError


@dataclass
class StrapdownOptions:
    """Priors of the attitude errors and the iteration (units in the names). Defaults suit a
    consumer MEMS IMU whose initial attitude comes from levelling (tilt ≈ accelerometer offset / g)
    and a compass indoors."""

    tilt_sigma_deg: float = 2.0  # initial tilt error (levelling with a 20–35 mg accelerometer offset: 1–2°)
    heading_sigma_deg: float = 10.0  # initial heading error (a compass near steel)
    gyro_offset_sigma_rad_s: float = 0.005  # offset left after the initial rest (0.3 °/s: turn-on spread)
    gyro_scale_sigma: float = 0.02  # scale factor error (1)
    gyro_misalignment_sigma_rad: float = 0.01  # cross-axis sensitivity (0.6°)
    misalignment: bool = True  # estimate the six cross-axis terms too (else scale only)
    # the magnetometer as heading equations (about 2 a second, undisturbed samples), with a hard iron
    compass: bool | str = "auto"  # "auto": when the recording has a magnetometer
    compass_heading_sigma_deg: float = 5.0  # std of one compass equation as a heading (°)
    compass_rate_hz: float = 2.0
    hard_iron_sigma_ut: float = 50.0  # prior std of the hard iron left in the field (µT)
    declination_deg: float = 0.0  # magnetic north, ° east of true north
    # prior std of the declination's correction (°); None: 3° when the fixes are ENU (a geographic
    # frame: the site's declination is known), free in a local frame (a floor plan's y axis points
    # anywhere: the compass then gives heading changes only, and the start heading is searched)
    declination_sigma_deg: float | None = None
    # a gyro offset that wanders (rate random walk): piecewise linear between knots at fixes at least
    # `offset_knot_spacing_s` apart, each change with prior std walk·√(interval)
    gyro_offset_walk_rad_s_sqrt_s: float = 5e-5  # 0.003 °/s/√s
    offset_knot_spacing_s: float = 20.0
    offset_knots_most: int = 100
    # what the model leaves out on a long walk (the tilt's random walk leaking gravity, the
    # accelerometer's bias instability): a navigation-frame acceleration error, constant between
    # those knots, each with this prior std (m/s²); 0: none
    acceleration_error_sigma_m_s2: float = 0.01
    iterations: int = 12
    heading_starts: int = 8  # in a local frame, start headings tried (45° apart)
    start_iterations: int = 3  # iterations from each before the best goes on
    tolerance_rad: float = 1e-6


def split_options(options: dict) -> tuple[Options, StrapdownOptions]:
    """Keyword options into the double-integration ones and the strapdown ones."""
    names = {f.name for f in fields(StrapdownOptions)}
    mine = {k: v for k, v in options.items() if k in names}
    return Options(**{k: v for k, v in options.items() if k not in names}), StrapdownOptions(**mine)


class StrapdownFit:
    """The `free-strapdown` method."""

    name = "free-strapdown"

    def __init__(self, options: Options | None = None, strapdown: StrapdownOptions | None = None):
        self.options = options or Options()
        self.strapdown = strapdown or StrapdownOptions()

    def fit(self, recording: Recording, fixes: Fixes, q0: np.ndarray, gyro_offset: np.ndarray,
            magnetic_disturbance: np.ndarray | None = None) -> Solution:
        """`q0` (w, x, y, z) the initial attitude body → ENU, `gyro_offset` (rad/s) the offset
        estimated so far (the initial rest's), both also the priors' means; samples flagged in
        `magnetic_disturbance` give no compass equation."""
        if "gyroscope" not in recording or recording["gyroscope"].unit != "rad/s":
            raise NavinterpError(f"{self.name} needs a gyroscope channel in rad/s; the recording has "
                                 f"{sorted(recording.channels)}")
        o = self.strapdown
        r_start = Rotation.from_quat(np.asarray(q0, dtype=float)[[1, 2, 3, 0]])
        compass = self._compass(recording, magnetic_disturbance)
        geographic = fixes.frame_name == "ENU"
        notes = []
        started = time.perf_counter()
        if geographic:
            problem = _Problem(self, recording, fixes, r_start, gyro_offset, compass)
            state = problem.solve(problem.start(), o.iterations)
        else:
            # a local frame: its north is not the compass's. A few iterations from each of
            # `heading_starts` start headings; the one that fits best goes on.
            starts = []
            for turn in np.arange(o.heading_starts) * (2 * np.pi / o.heading_starts):
                problem = _Problem(self, recording, fixes, r_start, gyro_offset, compass, turn)
                starts.append((problem.solve(problem.start(), o.start_iterations), problem, turn))
            state, problem, turn = min(starts, key=lambda s: s[0].cost)
            state = problem.solve(state, o.iterations)
            notes.append(f"fixes in a local frame ({fixes.frame_name}): start heading turned by "
                         f"{np.degrees(turn):.0f}° (best of {o.heading_starts} starts); the compass gives heading "
                         "changes only")
        iterating = time.perf_counter() - started
        sol, converged = problem.solution(state)
        last = f"{state.history[-1]:.2g}" if state.history else "none"
        sol.notes.extend(notes)
        sol.notes.append(f"attitude from the gyro integrated once; its errors solved from the fixes in "
                         f"{len(state.history)} Levenberg–Marquardt iterations (last correction {last} rad"
                         f"{'' if converged else ', not converged'})")
        sol.metadata["iteration_steps_rad"] = list(state.history)
        # for the speed benchmark: the iterations' time (set-up, linearisations, trials; not the filter
        # before or the path after) and the attitudes integrated in them (in a local frame: by the
        # start that went on)
        sol.metadata["iterations_s"] = iterating
        sol.metadata["attitudes_integrated"] = problem.integrations
        return sol

    def _prior_sigma(self, terms, compass: bool, knots: np.ndarray | None, geographic: bool) -> np.ndarray:
        o = self.strapdown
        tilt, heading = np.radians(o.tilt_sigma_deg), np.radians(o.heading_sigma_deg)
        gyro = [o.gyro_scale_sigma if i == j else o.gyro_misalignment_sigma_rad for i, j in terms]
        walk: list[float] | np.ndarray = [] if knots is None else np.repeat(
            o.gyro_offset_walk_rad_s_sqrt_s * np.sqrt(np.diff(knots)), 3)
        declination = o.declination_sigma_deg
        if declination is None:
            declination = 3.0 if geographic else 180.0
        magnetic = [o.hard_iron_sigma_ut] * 3 + [np.radians(declination)] if compass else []
        return np.concatenate([[tilt, tilt, heading], np.full(3, o.gyro_offset_sigma_rad_s), gyro, walk, magnetic])

    def _compass(self, recording: Recording, disturbance: np.ndarray | None) -> Compass | None:
        o = self.strapdown
        if o.compass is False or (o.compass == "auto" and "magnetometer" not in recording):
            return None
        if "magnetometer" not in recording:
            raise NavinterpError(f"{self.name}: compass=True but the recording has no magnetometer channel")
        field = np.asarray(recording["magnetometer"].data, dtype=float)
        t = recording.t
        step = max(1, round((len(t) - 1) / (t[-1] - t[0]) / o.compass_rate_hz))
        usable = np.all(np.isfinite(field), axis=1)
        if disturbance is not None:
            usable &= ~np.asarray(disturbance, dtype=bool)
        samples = np.flatnonzero(usable)[::step]
        if len(samples) < 3:
            return None
        return Compass(field, samples, np.zeros(3), np.radians(o.compass_heading_sigma_deg),
                       np.radians(o.declination_deg))


# relative change of the cost below which a step's promised decrease is rounding (the cost, a χ² of
# hundreds, sums thousands of terms)
COST_PRECISION = 1e-12


@dataclass
class _State:
    """Where the iteration stands: θ, the attitude it gives (quaternions, rotation matrices), the
    cost, the linear estimate there and its equations, and the steps taken (rad)."""

    theta: np.ndarray
    q: np.ndarray
    C: np.ndarray
    cost: float
    base: Estimate  # the linear estimate at this attitude …
    system: System  # … and its equations, which the linearisation extends
    history: tuple[float, ...] = ()
    converged: bool = False  # a step below the tolerance or promising no decrease, or no damped step lowers the cost
    linearised: System | None = None  # the system linearised at this θ, once had


class _Problem:
    """One free-strapdown least-squares problem: θ ↦ attitude, cost and linearisation, and the
    Levenberg–Marquardt loop over it. θ: the initial attitude correction (rad), the gyro offset
    minus b0 (rad/s), the δM terms, the offset's changes at the knots (rad/s); with a compass the
    hard iron (µT) and the declination's correction (rad); prior N(0, σ) on each."""

    def __init__(self, fit: StrapdownFit, recording: Recording, fixes: Fixes, r_start: Rotation,
                 gyro_offset: np.ndarray, compass: Compass | None, turn: float = 0.0):
        """`turn` (rad): the start attitude turned about up first (a local frame's start heading),
        and magnetic north with it (D' = D − turn)."""
        o = fit.strapdown
        self.o, self.recording, self.fixes, self.turn = o, recording, fixes, turn
        self.r_start = Rotation.from_rotvec([0.0, 0.0, turn]) * r_start
        self.compass = None if compass is None else replace(compass, declination_rad=compass.declination_rad - turn)
        self.t = recording.t
        self.w = np.ascontiguousarray(recording["gyroscope"].data, dtype=float)
        self.a = np.asarray(recording["accelerometer"].data, dtype=float)
        self.w_mid = _core.midpoint_values(self.t, self.w)  # RK4's midpoint rates, raw
        self.di = DoubleIntegration(fit.name, fit.options)
        self.prepared = self.di.prepare(recording, fixes)  # rests, still periods, fix checks: once
        self.center: np.ndarray | None = None  # the first offset estimate, from the start's attitude
        self.integrations = 0  # attitudes integrated (states evaluated)
        self.b0 = np.asarray(gyro_offset, dtype=float)
        self.terms = gyro_terms(o.misalignment)
        self.knots = (offset_knots(self.t, fixes.t, o.offset_knot_spacing_s, o.offset_knots_most)
                      if o.gyro_offset_walk_rad_s_sqrt_s > 0 else None)
        self.sigma = fit._prior_sigma(self.terms, compass is not None, self.knots, fixes.frame_name == "ENU")
        self.blocks: tuple[Block, ...] = ()  # further unknowns the attitude's do not move
        if o.acceleration_error_sigma_m_s2 > 0 and self.knots is not None:  # a walk long enough for knots
            error = AccelerationError.between_knots(self.knots, tuple(self.prepared.axes))
            self.blocks = (Block(error, np.zeros(len(error)), np.full(len(error), o.acceleration_error_sigma_m_s2)),)
        self.n_att = len(self.sigma) - (4 if compass is not None else 0)
        self.n_fixed = GYRO_TERMS_START + len(self.terms)
        self.rates = np.abs(self.w).mean(axis=0).max()  # for judging a δM step as an angle
        self.span = self.t[-1] - self.t[0]

    def calibration(self, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """θ's gyro calibration: the offset's knot times (s) and values there (rad/s; piecewise
        linear between them) and M (ω = (I + M)⁻¹(ω_m − b) to first order)."""
        return gyro_calibration(theta, self.terms, self.knots, self.t[0], self.b0 + theta[GYRO_OFFSET])

    def offset_corrected_rate(self, theta) -> np.ndarray:
        """ω_m − b(t) at the samples (rad/s), what the attitude errors' rate terms are linear in."""
        knots, offsets, _ = self.calibration(theta)
        return _core.gyro_rate_corrected(self.t, self.w, np.ascontiguousarray(knots), np.ascontiguousarray(offsets))

    def attitude(self, theta):
        """θ's attitude: quaternions and rotation matrices (the calibration applied in the Rust
        integration's loop, to the samples and to the RK4 midpoint rates interpolated once)."""
        self.integrations += 1
        r0 = Rotation.from_rotvec(theta[PSI0]) * self.r_start
        knots, offsets, M = self.calibration(theta)
        return _core.strapdown_attitude(self.t, self.w, r0.as_quat()[[3, 0, 1, 2]].tolist(), midpoints=self.w_mid,
                                        offset_knots=np.ascontiguousarray(knots), offsets=np.ascontiguousarray(offsets),
                                        misalignment=M)

    def compass_at(self, theta) -> Compass | None:
        c, n = self.compass, self.n_att
        if c is None:
            return None
        return replace(c, hard_iron=theta[n:n + 3], declination_rad=c.declination_rad + theta[n + 3])

    def state(self, theta) -> _State:
        """θ's attitude and cost: min over the linear unknowns of the fix misfit and priors, plus
        θ's prior and the compass misfit."""
        q, C = self.attitude(theta)
        # the fixes' geometry does not depend on θ: checked at the start only
        system = self.di.system(self.recording, self.fixes, q, self.blocks, self.prepared, self.center)
        est = self.di.solve(system, check=self.center is None, covariance=False)
        self.center = est.setup.center  # the sums' centering, kept: the same unknowns throughout
        J = est.fit.chi2 + float(np.sum((theta / self.sigma) ** 2))
        compass = self.compass_at(theta)
        if compass is not None:
            J += compass.misfit(C)
        return _State(theta, q, C, J, est, system)

    def start(self) -> _State:
        return self.state(np.zeros(len(self.sigma)))

    def linearised(self, s: _State) -> AttitudeErrors:
        accel = s.base.x[SCALE] * (self.a - s.base.setup.center) - s.base.x[OFFSET_C]  # calibrated, to linearise about
        return AttitudeErrors(self.t, s.C, rotate(s.C, accel), self.offset_corrected_rate(s.theta),
                              self.o.misalignment, self.compass_at(s.theta), self.knots)

    def solve(self, s: _State, iterations: int) -> _State:
        """Levenberg–Marquardt from `s`: damp towards the current θ until the cost falls; stop
        when an undamped correction is below the tolerance (as an angle over the recording) or
        its linearised cost is no lower than the cost to `COST_PRECISION` — then not taken here,
        but to first order by `solution` from the same linearisation, kept."""
        lam, p = 0.0, len(s.theta)
        for _ in range(iterations):
            # the linearised system once; each damping only changes the prior of θ's correction
            system = self.di.extended(s.system, Block(self.linearised(s), -s.theta, self.sigma))
            s = replace(s, linearised=system)
            trial = None
            for _ in range(12):
                mean, sigma = system.prior.mean.copy(), system.prior.sigma.copy()
                mean[-p:], sigma[-p:] = -s.theta / (1 + lam), self.sigma / np.sqrt(1 + lam)
                linear = self.di.solve(system, Prior(mean, sigma), check=False, covariance=False)
                dx = linear.x[-p:]  # θ's comes last
                step = self._step(dx)
                # Gauss–Newton's own step (undamped: its χ² is the linearised cost's) is below the
                # tolerance, or promises no decrease the cost could show: converged
                if lam == 0.0 and (step < self.o.tolerance_rad or s.cost - linear.fit.chi2 <= COST_PRECISION * s.cost):
                    return replace(s, history=(*s.history, step), converged=True)
                candidate = self.state(s.theta + dx)
                if candidate.cost < s.cost:
                    trial = candidate
                    break
                lam = max(10 * lam, 1e-2)
            if trial is None:  # not even a tiny step lowers the cost: a minimum, to the cost's precision
                return replace(s, converged=True)
            lam = lam / 10 if lam > 1e-3 else 0.0
            s = replace(trial, history=(*s.history, step))
            if step < self.o.tolerance_rad:
                return replace(s, converged=True)
        return s

    def _step(self, dx: np.ndarray) -> float:
        """A correction of θ as the largest angle it makes over the recording (rad)."""
        n, m = self.n_fixed, self.n_att
        return float(max(np.abs(dx[PSI0]).max(), np.abs(dx[GYRO_OFFSET]).max() * self.span,
                         np.abs(dx[6:n]).max() * self.rates * self.span, np.abs(dx[n:m]).max(initial=0.0) * self.span))

    def solution(self, s: _State) -> tuple[Solution, bool]:
        """The final linearisation, undamped: the covariance and a first-order last correction."""
        system = s.linearised or self.di.extended(s.system, Block(self.linearised(s), -s.theta, self.sigma))
        errors = system.blocks[-1].unknowns
        est = self.di.solve(system)
        dx = est.x[est.slices[-1]]
        sol = self.di.solution(self.recording, self.fixes, est)
        sol.method = self.di.name
        sol.attitude = s.q
        prior_means = np.concatenate([np.zeros(3), self.b0, np.zeros(len(s.theta) - 6)])
        prior_means[2] += self.turn  # relative to the start attitude given, and to the declination given
        if self.compass is not None:
            prior_means[-1] -= self.turn
        totals = prior_means + s.theta + dx
        for name, value, mean in zip(errors.names, totals, prior_means, strict=True):  # totals beside the priors
            p = sol.parameters[name]
            sol.parameters[name] = Parameter(name, float(value), p.sigma, p.unit, p.source, float(mean),
                                             p.prior_sigma, p.information, p.description)
        return sol, s.converged
