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

from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.spatial.transform import Rotation

from .. import _core
from ..errors import NavinterpError
from ..model import Fixes, Recording
from .attitude_errors import AttitudeErrors, Compass, gyro_terms, offset_knots, rotate
from .double_integration import Block, DoubleIntegration, Options
from .solution import Parameter, Solution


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
    # a gyro offset that wanders (rate random walk): piecewise linear between knots at fixes at least
    # `offset_knot_spacing_s` apart, each change with prior std walk·√(interval)
    gyro_offset_walk_rad_s_sqrt_s: float = 5e-5  # 0.003 °/s/√s
    offset_knot_spacing_s: float = 20.0
    offset_knots_most: int = 40
    iterations: int = 12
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
        t = recording.t
        w = np.asarray(recording["gyroscope"].data, dtype=float)
        a = np.asarray(recording["accelerometer"].data, dtype=float)
        di = DoubleIntegration(self.name, self.options)
        b0 = np.asarray(gyro_offset, dtype=float)
        terms = gyro_terms(o.misalignment)
        compass = self._compass(recording, magnetic_disturbance)
        knots = (offset_knots(t, fixes.t, o.offset_knot_spacing_s, o.offset_knots_most)
                 if o.gyro_offset_walk_rad_s_sqrt_s > 0 else None)
        sigma = self._prior_sigma(terms, compass is not None, knots)
        n_att = len(sigma) - (3 if compass is not None else 0)
        n_fixed = 6 + len(terms)
        # θ: the initial attitude correction (rad), the gyro offset minus b0 (rad/s), the δM terms,
        # the hard iron (µT, with a compass); prior N(0, σ) on each
        theta = np.zeros(len(sigma))
        r_start = Rotation.from_quat(np.asarray(q0, dtype=float)[[1, 2, 3, 0]])
        rates = np.abs(w).mean(axis=0).max()  # for judging a δM step as an angle
        span = t[-1] - t[0]

        def attitude(theta):
            r0 = Rotation.from_rotvec(theta[:3]) * r_start
            b = b0 + theta[3:6]
            M = np.zeros((3, 3))
            for k, (i, j) in enumerate(terms):
                M[i, j] = theta[6 + k]
            if knots is not None:  # the offset's changes, piecewise linear between the knots
                at_knots = np.vstack([np.zeros(3), np.cumsum(theta[n_fixed:n_att].reshape(-1, 3), axis=0)])
                b = b + np.column_stack([np.interp(t, knots, at_knots[:, i]) for i in range(3)])
            rate = w - b
            corrected = np.ascontiguousarray(rate - rate @ M.T)  # ω = (I + M)⁻¹(ω_m − b) to first order
            q = _core.strapdown(t, corrected, np.zeros_like(corrected), r0.as_quat()[[3, 0, 1, 2]].tolist(),
                                [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])[0]
            return q, Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix(), rate

        def cost(theta, q, C):
            """min over the linear unknowns of the fix misfit and priors, plus θ's prior."""
            est = di.estimate(recording, fixes, q)
            J = est.fit.chi2 + float(np.sum((theta / sigma) ** 2))
            if compass is not None:
                J += compass.misfit(C, theta[n_att:])
            return J, est

        def linearised(C, rate, base, theta):
            accel = base.x[:3] * (a - base.setup[3]) - base.x[3:6]  # calibrated, to linearise about
            here = None if compass is None else replace(compass, hard_iron=theta[n_att:])
            return AttitudeErrors(t, C, rotate(C, accel), rate, o.misalignment, here, knots)

        q, C, rate = attitude(theta)
        J, base = cost(theta, q, C)
        lam, history = 0.0, []
        for _ in range(o.iterations):
            errors = linearised(C, rate, base, theta)
            accepted = False
            for _ in range(12):  # Levenberg–Marquardt: damp towards the current θ until the cost falls
                block = Block(errors, -theta / (1 + lam), sigma / np.sqrt(1 + lam))
                dx = di.estimate(recording, fixes, q, extra=(block,)).x[-len(theta):]  # the block is last
                q_trial, C_trial, rate_trial = attitude(theta + dx)
                J_trial, est_trial = cost(theta + dx, q_trial, C_trial)
                if J_trial < J:
                    accepted = True
                    break
                lam = max(10 * lam, 1e-2)
            if not accepted:
                break
            theta, q, C, rate, J, base = theta + dx, q_trial, C_trial, rate_trial, J_trial, est_trial
            lam = lam / 10 if lam > 1e-3 else 0.0
            step = max(np.abs(dx[:3]).max(), np.abs(dx[3:6]).max() * span,
                       np.abs(dx[6:n_fixed]).max() * rates * span, np.abs(dx[n_fixed:n_att]).max(initial=0.0) * span)
            history.append(float(step))
            if step < o.tolerance_rad:
                break
        # the final linearisation, undamped: the covariance and a first-order last correction
        errors = linearised(C, rate, base, theta)
        est = di.estimate(recording, fixes, q, extra=(Block(errors, -theta, sigma),))
        dx = est.x[est.slices[-1]]
        sol = di.solution(recording, fixes, est)
        sol.method = self.name
        sol.attitude = q
        prior_means = np.concatenate([np.zeros(3), b0, np.zeros(len(theta) - 6)])
        self._report_totals(sol, errors, prior_means + theta + dx, prior_means)
        converged = bool(history) and history[-1] < o.tolerance_rad
        last = f"{history[-1]:.2g}" if history else "none"
        sol.notes.append(f"attitude from the gyro integrated once; its errors solved from the fixes in {len(history)} "
                         f"Levenberg–Marquardt iterations (last correction {last} rad"
                         f"{'' if converged else ', not converged'})")
        sol.metadata["iteration_steps_rad"] = history
        return sol

    def _prior_sigma(self, terms, compass: bool, knots: np.ndarray | None) -> np.ndarray:
        o = self.strapdown
        tilt, heading = np.radians(o.tilt_sigma_deg), np.radians(o.heading_sigma_deg)
        gyro = [o.gyro_scale_sigma if i == j else o.gyro_misalignment_sigma_rad for i, j in terms]
        walk = [] if knots is None else np.repeat(o.gyro_offset_walk_rad_s_sqrt_s * np.sqrt(np.diff(knots)), 3)
        return np.concatenate([[tilt, tilt, heading], np.full(3, o.gyro_offset_sigma_rad_s), gyro, walk,
                               np.full(3 if compass else 0, o.hard_iron_sigma_ut)])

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

    def _report_totals(self, sol: Solution, errors: AttitudeErrors, totals, prior_means) -> None:
        """The block's parameters as totals (all corrections so far) beside the priors' means."""
        for name, value, mean in zip(errors.names, totals, prior_means, strict=True):
            p = sol.parameters[name]
            sol.parameters[name] = Parameter(name, float(value), p.sigma, p.unit, p.source, float(mean),
                                             p.prior_sigma, p.information, p.description)
