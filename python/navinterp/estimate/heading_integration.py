"""Single integration with heading: the thesis's parallel/single and free/single scenarios, as a
small nonlinear least-squares problem (DIGEST error 2) instead of a symbolic solve.

Model (horizontal plane of the fixes' frame, ENU unless the fixes say otherwise; body frame of
the board): with ψ_i the heading of the travel axis per sample (ENU yaw: from the frame's x axis,
counter-clockwise, unwrapped), δ an unknown constant heading offset (magnetic vs. map north, a
board mounted askew, declination), u_i the speed and c an optional constant drift ("current"),

    p(t_k) = s0 + Σ_{i<k} u_i·(cos(ψ_i + δ), sin(ψ_i + δ))·Δt_i + c·(t_k − t_0).

The speed is linear in its parameters θ, u_i = Σ_j θ_j·B_ij:
  - "constant":      u = v                                   (θ = v)
  - "channel":       u = σ·m_i, m a measured speed channel   (θ = σ)
  - "accelerometer": u = σ·A_i + b·τ_i + u0, A_i = Σ_{l<i}(a_l − ā)·Δt_l the along-track specific
                     force integrated once after subtracting its mean ā (DIGEST error 3: centered
                     sums); offset o = ā − b/σ, start speed u0 (θ = σ, b, u0).
Hence p(t_k) = s0 + R(δ)·Σ_j θ_j·S_j(k) + c·τ_k with S_j(k) = Σ_{i<k} B_ij·(cos ψ_i, sin ψ_i)·Δt_i:
the per-sample sums are cumulative sums (vectorised, once); every Gauss–Newton iteration then
costs O(fixes). Solved by Levenberg–Marquardt (`scipy.optimize.least_squares(method="lm")`) with
the analytic Jacobian ∂p/∂s0 = I, ∂p/∂δ = R'(δ)·Σθ_j S_j, ∂p/∂θ_j = R(δ)·S_j, ∂p/∂c = τ·I; fix
rows weighted by 1/σ_fix, priors as extra rows; standard errors from (JᵀWJ)⁻¹ at the solution.

z: linear between the fixes that give a height, else NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Parameter, Solution
from .baselines import (
    bridge_variance,
    fix_sigma,
    heading_from_attitude,
    horizontal_fixes,
    misfit_variance,
    resolve_heading,
)
from .fix_checks import TooFewFixesError
from .least_squares import RANK_TOLERANCE
from .parameters import source_of

SPEED_MODES = ("constant", "channel", "accelerometer", "segments")


@dataclass
class HeadingOptions:
    """Settings of the heading-integration methods (units in the names)."""

    speed: str = "constant"  # "constant", "channel", "accelerometer" or "segments" (one speed per segment)
    speed_channel: str = "speed"  # channel (m/s) for speed="channel"; "depth-rate": from the depth rate
    speed_m_s: float | None = None  # prior mean of the constant or per-segment speeds (m/s); None: none, or
    # for speed="segments" the constant-speed fit's
    speed_sigma_m_s: float | None = None  # prior std of those speeds (m/s); None: half the prior mean
    horizontal_speed: str = "auto"  # a channel speed × cos(pitch): "on", "off", "auto" (on with a depth channel)
    current: bool = False  # estimate a constant drift c (2 unknowns)
    current_sigma_m_s: float = 1.0  # prior std of each current component (m/s); inf = none
    scale_sigma: float = float("inf")  # prior std of the speed scale about 1 (channel/accelerometer); inf = none
    heading_offset_prior: tuple[float, float] | None = None  # (mean, std) rad, None = none
    fix_sigma_m: float = 0.5  # std of a fix that gives none (m)
    forward_axis: int = 0  # body axis of travel (0 = x, 1 = y; phone held flat: 1)
    declination_deg: float = 0.0  # ° east of true north, added to a heading computed from the magnetometer
    tilt_window_s: float = 1.0  # accelerometer moving average for the compass tilt (s)
    path_noise_m2_s: float | None = None  # random-walk intensity of the path between fixes; None: from the residuals
    max_iterations: int = 100


def _names(mode: str, current: bool, segments: int = 1) -> list[str]:
    theta = {"constant": ["speed"], "channel": ["speed_scale"],
             "accelerometer": ["speed_scale", "b", "u0"],
             "segments": [f"speed_{k}" for k in range(segments)]}[mode]
    return ["s0_x", "s0_y", "heading_offset", *theta] + (["current_x", "current_y"] if current else [])


def _rot(d: float) -> np.ndarray:
    c, s = np.cos(d), np.sin(d)
    return np.array([[c, -s], [s, c]])


def _drot(d: float) -> np.ndarray:
    c, s = np.cos(d), np.sin(d)
    return np.array([[-s, -c], [c, -s]])


# the heading model's unknowns in x: the start position s0 (m, x and y), the heading offset δ (rad),
# the speed terms θ (`theta_slice(m)`: m of them, per speed basis), and the current c (m/s, x and y;
# `current_slice(m)`) when it is estimated
START, OFFSET, THETA0 = slice(0, 2), 2, 3


def theta_slice(m: int) -> slice:
    """Where the m speed terms θ sit in x."""
    return slice(THETA0, THETA0 + m)


def current_slice(m: int) -> slice:
    """Where the current c (x, y) sits in x, after m speed terms."""
    return slice(THETA0 + m, THETA0 + m + 2)


class _HeadingModel:
    """p = s0 + R(δ) Σ θ_j S_j + c τ at the given rows of S (m, n, 2) and τ (n,)."""

    def __init__(self, S: np.ndarray, tau: np.ndarray, current: bool):
        self.S, self.tau, self.current = S, tau, current
        self.m = S.shape[0]

    @property
    def n_params(self) -> int:
        return THETA0 + self.m + (2 if self.current else 0)

    def split(self, x):
        th = x[theta_slice(self.m)]
        c = x[current_slice(self.m)] if self.current else np.zeros(2)
        return x[START], x[OFFSET], th, c

    def position(self, x) -> np.ndarray:
        s0, d, th, c = self.split(x)
        v = np.tensordot(th, self.S, axes=1)  # (n, 2)
        return s0 + v @ _rot(d).T + self.tau[:, None] * c

    def jacobian(self, x) -> np.ndarray:
        """(n, 2, P): ∂p/∂x per row."""
        _, d, th, _ = self.split(x)
        n = len(self.tau)
        J = np.zeros((n, 2, self.n_params))
        J[:, 0, 0] = J[:, 1, 1] = 1.0
        v = np.tensordot(th, self.S, axes=1)
        J[:, :, 2] = v @ _drot(d).T
        R = _rot(d)
        for j in range(self.m):
            J[:, :, 3 + j] = self.S[j] @ R.T
        if self.current:
            J[:, 0, current_slice(self.m).start] = J[:, 1, current_slice(self.m).start + 1] = self.tau
        return J


def _ones(n: int) -> np.ndarray:
    """A read-only column of n ones that costs no memory (zero stride)."""
    return np.broadcast_to(np.float64(1.0), (n,))


def _is_one(col: np.ndarray) -> bool:
    return col.strides == (0,) and float(col[0]) == 1.0


CHUNK = 1 << 14  # samples per block of the per-sample outputs (their temporaries stay in the cache)


def _speed_sums(t: np.ndarray, trig: tuple[np.ndarray, np.ndarray], cols: list[np.ndarray]) -> np.ndarray:
    """S_j(k) = Σ_{i<k} B_ij·(cos ψ_i, sin ψ_i)·Δt_i at every sample, (m, 2, N): one product and one
    float64 cumulative sum per column and axis, written in place (no (m, N, 2) temporaries)."""
    n = len(t)
    dt = np.diff(t)
    S = np.empty((len(cols), 2, n))
    S[:, :, 0] = 0.0
    tmp = np.empty(n - 1)
    for a in (0, 1):
        base = np.multiply(trig[a][:-1], dt, out=tmp if len(cols) == 1 and _is_one(cols[0]) else None)
        for j, col in enumerate(cols):
            if _is_one(col):
                np.cumsum(base, out=S[j, a, 1:])
            else:
                np.multiply(col[:-1], base, out=tmp)
                np.cumsum(tmp, out=S[j, a, 1:])
    return S


def _jacobian_maps(x: np.ndarray, m: int, current: bool) -> list[np.ndarray]:
    """Per axis a, the (P, k) matrix L_a with ∂p_a/∂x = L_a·w at a sample, w = (1, S_0x, S_0y, …,
    S_(m−1)x, S_(m−1)y[, τ]): the Jacobian is linear in the sums, so a block of its rows is one small
    matrix product instead of an (N, 2, P) array."""
    d, th = x[OFFSET], x[theta_slice(m)]
    cd, sd = np.cos(d), np.sin(d)
    k = 1 + 2 * m + (1 if current else 0)
    maps = []
    for a in (0, 1):
        L = np.zeros((len(x), k))
        L[a, 0] = 1.0  # s0
        for j in range(m):
            # ∂p/∂δ = R'(δ)·Σθ_j S_j, ∂p/∂θ_j = R(δ)·S_j (rows of R' = [[−s, −c], [c, −s]], R = [[c, −s], [s, c]])
            rd, rr = ((-sd, -cd), (cd, -sd)) if a == 0 else ((cd, -sd), (sd, cd))
            L[2, 1 + 2 * j], L[2, 2 + 2 * j] = rd[0] * th[j], rd[1] * th[j]
            L[THETA0 + j, 1 + 2 * j], L[THETA0 + j, 2 + 2 * j] = rr
        if current:
            L[current_slice(m).start + a, k - 1] = 1.0  # c·τ
        maps.append(L)
    return maps


def _path_outputs(t, S, cols, trig, x, cov, current, bridge):
    """Position, velocity (x, y; z left for the caller) and σ (x, y) at every sample, in blocks of
    `CHUNK` samples: p = s0 + R(δ)·Σθ_j S_j + c·τ, v = (Σθ_j B_j)·(cos(ψ+δ), sin(ψ+δ)) + c (the
    angle sum from the cos ψ, sin ψ of the sums), σ² = J_a C J_aᵀ + the random walk `bridge`, with
    J_a = L_a·w (`_jacobian_maps`). (Expanding σ² as one quadratic form wᵀ L_aᵀ C L_a w would be
    cheaper but loses digits: S and τ reach 10⁴ while σ² is small.)"""
    n, m = len(t), len(cols)
    s0, d, th = x[START], x[OFFSET], x[theta_slice(m)]
    c = x[current_slice(m)] if current else np.zeros(2)
    cd, sd = np.cos(d), np.sin(d)
    maps = [(L[:, 1:], L[:, :1]) for L in _jacobian_maps(x, m, current)]
    pos, vel, sig = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    vel[:, 2] = np.nan
    t0 = t[0]
    Sw = S.reshape(2 * m, n)  # rows S_0x, S_0y, S_1x, …
    k = Sw.shape[0] + (1 if current else 0)
    W = np.empty((k, CHUNK))
    for lo in range(0, n, CHUNK):
        hi = min(n, lo + CHUNK)
        sl, w = slice(lo, hi), W[:, :hi - lo]
        w[:2 * m] = Sw[:, sl]
        tau = np.subtract(t[sl], t0, out=w[-1]) if current else None
        vx, vy = th[0] * S[0, 0, sl], th[0] * S[0, 1, sl]
        for j in range(1, m):
            vx += th[j] * S[j, 0, sl]
            vy += th[j] * S[j, 1, sl]
        px = cd * vx - sd * vy + s0[0]
        py = sd * vx + cd * vy + s0[1]
        if current:
            px += c[0] * tau
            py += c[1] * tau
        pos[sl, 0], pos[sl, 1] = px, py
        u = sum(th[j] * (1.0 if _is_one(col) else col[sl]) for j, col in enumerate(cols))
        cp, sp = trig[0][sl], trig[1][sl]
        vel[sl, 0] = u * (cp * cd - sp * sd) + c[0]
        vel[sl, 1] = u * (sp * cd + cp * sd) + c[1]
        for a, (L, l0) in enumerate(maps):
            J = L @ w
            J += l0
            var = np.einsum("pc,pc->c", cov @ J, J)
            var += bridge[sl]
            np.sqrt(var, out=sig[sl, a])
    return pos, vel, sig


def step_activity(recording: Recording, window_s: float = 1.0) -> np.ndarray:
    """A walking-speed proxy (m/s², not a speed): the moving standard deviation of the
    accelerometer norm over `window_s`. Zero when standing, roughly proportional to the step
    effort when walking; use as `speed` with speed="channel" (the scale is solved)."""
    from .baselines import moving_average

    a = np.linalg.norm(recording["accelerometer"].data, axis=1)
    m = moving_average(a, recording.t, window_s)
    return np.sqrt(np.maximum(moving_average(a * a, recording.t, window_s) - m * m, 0.0))


class HeadingIntegration:
    """Single integration + heading, parallel board: speed × heading integrated once, with the
    speed calibration, a heading offset, the start position and optionally a constant current
    solved from the fixes (horizontal).

    Unknowns: s0 (2), heading offset δ (1), speed parameters (constant: v; channel: scale σ;
    accelerometer: scale σ, offset (as b = −σ·δo), start speed u0), current c (2, optional, prior
    N(0, `current_sigma_m_s`)). Minimum: fixes with x and y at ⌈unknowns without a prior / 2⌉
    distinct times, and at least 2 (constant or channel speed: 2; accelerometer: 3; current adds 1
    when it has no prior). Geometry that leaves a combination free (e.g. a mover that never
    moves, or fixes at one place) is reported as such.

    `heading` (N,) rad: ENU yaw of the travel axis (from east, counter-clockwise); if not given,
    the tilt-compensated compass of `navinterp.attitude` (magnetometer must be calibrated).
    """

    name = "parallel-heading"  # its --method name

    def __init__(self, options: HeadingOptions | None = None, name: str | None = None):
        self.options = options or HeadingOptions()
        if self.options.speed not in SPEED_MODES:
            raise NavinterpError(f"speed must be one of {SPEED_MODES}, got {self.options.speed!r}")
        if name:
            self.name = name

    # -- inputs -------------------------------------------------------------------------------
    def _heading(self, recording, heading, attitude):
        o = self.options
        if attitude is not None:
            raise NavinterpError(f"{self.name} is the parallel-board method: give `heading`; for an attitude "
                                 f"use FreeHeadingIntegration")
        if heading is None and "magnetometer" not in recording and "gyroscope" in recording:
            from .baselines import gyro_heading

            # no compass: the gyro's heading, relative to the start; the heading offset is solved
            return (gyro_heading(recording, o.forward_axis),
                    "no magnetometer: heading from the gyro (relative to the start), its offset solved from the fixes")
        return resolve_heading(recording, heading, o.forward_axis, float(np.radians(o.declination_deg)),
                                         o.tilt_window_s, self.name)

    def _along_track(self, recording, attitude):
        """Along-track specific force (m/s²) for speed="accelerometer": the forward body axis (a
        parallel board stays level)."""
        return np.asarray(recording["accelerometer"].data[:, self.options.forward_axis], dtype=float)

    def _basis(self, recording, attitude, speed=None, ft=None) -> tuple[list[np.ndarray], dict, list[str]]:
        """Speed basis columns B_j (each (N,); u = Σ_j θ_j·B_j), plus what is needed to report the
        parameters, and notes. A column of ones is a zero-stride view (`_is_one`): no array, no
        product. speed="segments": column k is 1 on the samples of segment k between the fixes at
        `ft` (before the first fix: segment 0; after the last: the last), times cos(pitch) for a
        diving animal (`animal_speed.horizontal`)."""
        cols, extra, note = self._basis_columns(recording, attitude, speed, ft)
        o = self.options
        notes = [note]
        if o.speed in ("channel", "segments", "constant") and o.horizontal_speed != "off" and speed is None:
            from .animal_speed import horizontal

            c, hnote = horizontal(recording, np.ones(len(recording.t)), o.forward_axis, o.horizontal_speed)
            if hnote is not None and not np.all(c == 1.0):
                cols = [c if _is_one(col) else col * c for col in cols]
            if hnote is not None:
                notes.append(hnote)
        return cols, extra, notes

    def _basis_columns(self, recording, attitude, speed=None, ft=None):
        o = self.options
        t = recording.t
        if o.speed == "segments":
            k = np.clip(np.searchsorted(ft, t, side="right") - 1, 0, len(ft) - 2)
            return [(k == j).astype(float) for j in range(len(ft) - 1)], {}, \
                f"one speed per segment between the {len(ft)} fixes (unknown)"
        if o.speed == "channel" and speed is not None:
            u = np.asarray(speed, dtype=float)
            if u.shape != (len(t),) or not np.all(np.isfinite(u)):
                raise NavinterpError(f"{self.name}: speed must be a finite ({len(t)},) array, got shape {u.shape}")
            return [u], {}, "speed proxy given by the caller × unknown scale"
        if o.speed == "constant":
            return [_ones(len(t))], {}, "constant speed (unknown)"
        if o.speed == "channel":
            from .animal_speed import DEPTH_RATE, speed_channel

            if o.speed_channel not in recording and o.speed_channel != DEPTH_RATE:
                raise NavinterpError(f"{self.name}: speed='channel' needs a {o.speed_channel!r} channel; the "
                                     f"recording has {sorted(recording.channels)}")
            u, _, unotes = speed_channel(recording, o.speed_channel, self.name, o.forward_axis)
            return [u], {}, "; ".join([*unotes, "× unknown scale"])
        if "accelerometer" not in recording or recording["accelerometer"].unit != "m/s^2":
            raise NavinterpError(f"{self.name}: speed='accelerometer' needs an accelerometer channel in m/s^2")
        a = self._along_track(recording, attitude)
        center = float(a.mean())
        A = np.empty(len(t))
        A[0] = 0.0
        np.subtract(a[:-1], center, out=A[1:])
        A[1:] *= np.diff(t)
        np.cumsum(A[1:], out=A[1:])
        return [A, t - t[0], _ones(len(t))], {"center": center}, \
            "speed integrated from the along-track accelerometer (scale, offset, start speed unknown)"

    # -- fit ----------------------------------------------------------------------------------
    def fit(self, recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
            attitude: np.ndarray | None = None, speed: np.ndarray | None = None) -> Solution:
        """`speed` (N,): with speed="channel", a speed or speed proxy (any unit, e.g.
        `step_activity`) instead of the recording's channel; its scale is the unknown."""
        from scipy.optimize import least_squares

        o = self.options
        constant = None
        if o.speed == "segments":
            idx = horizontal_fixes(fixes, recording, 2, self.name, "a segment between two fixes")
            names = _names(o.speed, o.current, len(idx) - 1)
            if o.speed_m_s is None:  # the prior of every segment's speed: the constant-speed fit's
                from dataclasses import replace

                constant = type(self)(replace(o, speed="constant"), self.name).fit(
                    recording, fixes, heading=heading, attitude=attitude)
            prior_mean, prior_sigma = self._prior(names, constant)
            why = "a segment between two fixes"
        else:
            names = _names(o.speed, o.current)
            prior_mean, prior_sigma = self._prior(names)
            free = int(np.sum(~np.isfinite(prior_sigma)))
            needed = max(2, -(-free // 2))
            unknown = [n for n, s in zip(names, prior_sigma, strict=True) if not np.isfinite(s)]
            why = f"unknowns without a prior: {', '.join(unknown)}"
            idx = horizontal_fixes(fixes, recording, needed, self.name, why)
        psi, hnote = self._heading(recording, heading, attitude)
        cols, extra, snote = self._basis(recording, attitude, speed, fixes.t[idx])
        n_theta = len(cols)
        t = recording.t
        trig = np.cos(psi), np.sin(psi)  # once: the sums and the velocity share them
        S = _speed_sums(t, trig, cols)  # S_j at every sample, (m, 2, N)
        ft = fixes.t[idx]
        S_f = np.stack([np.column_stack([np.interp(ft, t, S[j, 0]), np.interp(ft, t, S[j, 1])])
                        for j in range(n_theta)])
        model = _HeadingModel(S_f, ft - t[0], o.current)
        F = fixes.position[idx, :2]
        w = 1.0 / fix_sigma(fixes, o.fix_sigma_m)[idx, :2]
        hasp = np.isfinite(prior_sigma)

        def resid(x):
            r = ((model.position(x) - F) * w).ravel()
            return np.concatenate([r, (x[hasp] - prior_mean[hasp]) / prior_sigma[hasp]])

        def jac(x):
            J = (model.jacobian(x) * w[:, :, None]).reshape(-1, model.n_params)
            return np.vstack([J, np.eye(model.n_params)[hasp] / prior_sigma[hasp, None]])

        x0 = self._initial(model, F, w, extra)
        if constant is not None:  # start from the constant-speed fit
            x0[START] = [constant.parameters[n].value for n in ("s0_x", "s0_y")]
            x0[OFFSET] = constant.parameters["heading_offset"].value
            x0[theta_slice(n_theta)] = constant.parameters["speed"].value
        self._check_rank(jac(x0), names, "at the initial guess")
        if len(resid(x0)) < model.n_params:
            raise TooFewFixesError(f"{self.name}: {len(resid(x0))} equations for {model.n_params} unknowns ({why})")
        res = least_squares(resid, x0, jac=jac, method="lm", x_scale="jac", max_nfev=o.max_iterations * 10)
        x = res.x
        # (δ + π, −θ) gives the same path: choose the branch that moves forward (mean speed > 0)
        col_means = np.array([c[0] if _is_one(c) else c.mean() for c in cols])
        if float(col_means @ x[theta_slice(n_theta)]) < 0:
            x = x.copy()
            x[OFFSET] += np.pi
            x[theta_slice(n_theta)] *= -1
            res = least_squares(resid, x, jac=jac, method="lm", x_scale="jac", max_nfev=o.max_iterations * 10)
            x = res.x
        x[OFFSET] = float(np.angle(np.exp(1j * x[OFFSET])))  # report the offset in (−π, π]
        Jw = jac(x)
        self._check_rank(Jw, names, "at the solution")
        cov = np.linalg.pinv(Jw.T @ Jw)
        r = resid(x)
        chi2 = float(r @ r)
        dof = int(len(r) - model.n_params)
        fit_res = F - model.position(x)
        s_f = fix_sigma(fixes, o.fix_sigma_m)[idx, :2]
        q = o.path_noise_m2_s
        if q is None:  # misfit beyond the fixes' own σ, per second of the gaps
            excess = max(0.0, float(np.sum(fit_res**2 - s_f**2)) / max(2 * dof, 1))
            q = excess / max(float(np.mean(np.diff(ft))), 1e-9) * 4.0
        # the path, velocity and σ (parameters + a random walk pinned at the fixes) at every sample
        pos, vel, sig = _path_outputs(t, S, cols, trig, x, cov, o.current, bridge_variance(t, ft, q))
        # speed × heading does not meet the fixes: its misfit there is the path's error at the fix (less
        # the fix's noise), which the bridge (pinned at the fixes) and the parameters' σ (from the fixes'
        # σ) leave out — σ at a fix stayed at the fix's while the path missed it by metres (issue 18)
        sig[:, :2] = np.sqrt(sig[:, :2] ** 2 + misfit_variance(t, ft, np.maximum(fit_res**2 - s_f**2, 0.0)))
        from .depth import height

        pos[:, 2], sig[:, 2], znote = height(recording, fixes, o.fix_sigma_m)
        residuals = np.full((len(fixes), 3), np.nan)
        residuals[idx, :2] = fit_res
        if np.isfinite(fixes.position[:, 2]).any():
            residuals[:, 2] = fixes.position[:, 2] - np.interp(fixes.t, t, pos[:, 2])
        params = self._parameters(names, x, cov, prior_mean, prior_sigma, extra)
        notes = [hnote, *snote, *([znote] if znote else []),
                 f"Levenberg–Marquardt (scipy least_squares, analytic Jacobian): {res.nfev} "
                 f"evaluations, chi²/dof = {chi2:.3g}/{dof}",
                 f"path between fixes: random walk of {q:.3g} m²/s per axis"
                 f"{' (from the residuals)' if o.path_noise_m2_s is None else ''}"]
        if o.speed == "segments":
            v = o.speed_m_s if constant is None else abs(constant.parameters["speed"].value)
            sv = o.speed_sigma_m_s if o.speed_sigma_m_s is not None else 0.5 * v if v is not None else None
            notes.append(f"{n_theta} per-segment speeds, prior " + (
                "none" if v is None else f"{v:.3g} ± {sv:.3g} m/s (" + (
                    "the constant-speed fit's" if constant is not None else "given") + ")"))
        from_prior = [p.name for p in params.values() if p.source == "prior"]
        if from_prior:
            notes.append("not determined by the fixes, taken from the prior: " + ", ".join(from_prior))
        if dof > 0 and chi2 / dof > 4:
            notes.append(f"chi²/dof = {chi2 / dof:.3g}: the model does not fit the fixes within their σ; the "
                         f"standard errors (from the fixes' σ) are too small by about √{chi2 / dof:.3g}")
        if not np.isfinite(pos[:, 2]).any():
            notes.append("no fix gives a height: z is not estimated (NaN)")
        return Solution(method=self.name, t=t, position=pos, position_sigma=sig, fixes=fixes, residuals=residuals,
                        parameters=params, covariance=cov, parameter_names=tuple(names), velocity=vel,
                        frame_name=fixes.frame_name, notes=notes,
                        metadata={"chi2": chi2, "dof": dof, "nfev": int(res.nfev), "heading": psi,
                                  "path_noise_m2_s": q, **extra})

    # -- pieces -------------------------------------------------------------------------------
    def _prior(self, names, constant=None):
        """Prior means and σ of the unknowns (σ = inf: none); `constant`: the constant-speed fit
        whose speed is the prior of the per-segment speeds."""
        o = self.options
        mean = np.zeros(len(names))
        sigma = np.full(len(names), np.inf)
        v = o.speed_m_s if constant is None else abs(constant.parameters["speed"].value)
        for i, n in enumerate(names):
            if n == "speed" or (n.startswith("speed_") and n[6:].isdigit()):
                if v is not None:
                    mean[i] = v
                    sigma[i] = o.speed_sigma_m_s if o.speed_sigma_m_s is not None else 0.5 * v
            elif n == "speed_scale":
                mean[i], sigma[i] = 1.0, o.scale_sigma
            elif n.startswith("current_"):
                sigma[i] = o.current_sigma_m_s
            elif n == "heading_offset" and o.heading_offset_prior is not None:
                mean[i], sigma[i] = o.heading_offset_prior
        return mean, sigma

    def _initial(self, model: _HeadingModel, F, w, extra) -> np.ndarray:
        """A linear start. Every speed column j gets its own complex factor z_j (a rotation and a
        scale) in p = s0 + Σ z_j·S_j (+ c τ), which is linear; δ0 = arg of the column that moves
        the path most, θ_j0 = Re(z_j·e^(−iδ0)). With too few equations for that, one complex
        factor on the first column alone."""
        n = len(model.tau)
        e0, e1 = np.tile([1.0, 0.0], (n, 1)), np.tile([0.0, 1.0], (n, 1))
        use = list(range(model.m)) if 2 * n >= 2 + 2 * model.m + (2 if model.current else 0) + 1 else [0]
        cols = [e0, e1]
        for j in use:
            cols += [model.S[j], np.column_stack([-model.S[j][:, 1], model.S[j][:, 0]])]
        cur = model.current and 2 * n >= len(cols) + 3
        if cur:
            cols += [np.column_stack([model.tau, np.zeros(n)]), np.column_stack([np.zeros(n), model.tau])]
        H = np.stack([c.ravel() for c in cols], axis=1) * w.ravel()[:, None]
        sol = np.linalg.lstsq(H, (F * w).ravel(), rcond=None)[0]
        z = sol[2:2 + 2 * len(use):2] + 1j * sol[3:3 + 2 * len(use):2]
        reach = np.array([abs(z[i]) * np.abs(model.S[j]).max() for i, j in enumerate(use)])
        k = int(np.argmax(reach))
        d0 = float(np.angle(z[k])) if abs(z[k]) > 0 else 0.0
        x0 = np.zeros(model.n_params)
        x0[START] = sol[:2]
        x0[OFFSET] = d0
        for i, j in enumerate(use):
            x0[THETA0 + j] = float((z[i] * np.exp(-1j * d0)).real)
        if cur:
            x0[current_slice(model.m)] = sol[-2:]
        return x0

    def _check_rank(self, J, names, where):
        norms = np.linalg.norm(J, axis=0)
        if np.any(norms == 0):
            missing = [names[i] for i in np.flatnonzero(norms == 0)]
            raise TooFewFixesError(f"{self.name}: no fix constrains {', '.join(missing)} ({where})")
        s, vt = np.linalg.svd(J / norms, full_matrices=False)[1:]
        if s[-1] < RANK_TOLERANCE * s[0] or s[-1] < 1e-7:
            null = vt[-1]
            involved = [names[i] for i in np.argsort(-np.abs(null)) if abs(null[i]) > 0.1]
            raise TooFewFixesError(
                f"{self.name}: the fixes do not determine {', '.join(involved)} ({where}; the fix geometry leaves "
                f"a combination of them free: fixes too few, too close in time, or the mover did not move)")

    def _parameters(self, names, x, cov, prior_mean, prior_sigma, extra) -> dict[str, Parameter]:
        units = {"s0_x": "m", "s0_y": "m", "heading_offset": "rad", "speed": "m/s", "speed_scale": "1",
                 **{n: "m/s" for n in names if n.startswith("speed_") and n[6:].isdigit()},
                 "b": "m/s^2", "u0": "m/s", "current_x": "m/s", "current_y": "m/s"}
        desc = {"s0_x": "start position, x", "s0_y": "start position, y",
                "heading_offset": "constant added to the heading (ENU yaw, counter-clockwise)",
                "speed": "constant speed", "speed_scale": "speed scale factor",
                "b": "σ·(−offset residual) of the along-track accelerometer", "u0": "speed at the first sample",
                "current_x": "constant drift, x", "current_y": "constant drift, y",
                **{n: f"speed on segment {n[6:]} between fixes" for n in names if n.startswith("speed_")
                   and n[6:].isdigit()}}
        out = {}
        for i, n in enumerate(names):
            sd = float(np.sqrt(max(cov[i, i], 0.0)))
            if np.isfinite(prior_sigma[i]):
                info = float(np.clip(1.0 - cov[i, i] / prior_sigma[i] ** 2, 0.0, 1.0))
                out[n] = Parameter(n, float(x[i]), sd, units[n], source_of(info), float(prior_mean[i]),
                                   float(prior_sigma[i]), info, desc[n])
            else:
                out[n] = Parameter(n, float(x[i]), sd, units[n], "fixes", description=desc[n])
        if "b" in names:  # along-track accelerometer offset o = ā − b/σ, delta method
            i, j = names.index("speed_scale"), names.index("b")
            s, b = x[i], x[j]
            g = np.array([b / s**2, -1.0 / s])
            sub = cov[np.ix_([i, j], [i, j])]
            out["offset"] = Parameter("offset", float(extra["center"] - b / s), float(np.sqrt(max(g @ sub @ g, 0.0))),
                                      "m/s^2", "fixes", description="along-track accelerometer offset")
        return out


class FreeHeadingIntegration(HeadingIntegration):
    """Single integration + heading, free-moving board: the heading is the azimuth of the travel
    axis taken from the board's attitude (tilt-compensated: the axis projected on the horizontal
    plane), so the board may roll and pitch. Same unknowns and minimum fixes as
    `HeadingIntegration`.

    `attitude` (N, 4) quaternions w x y z body → navigation frame (from the attitude stage, a
    phone's rotation vector, or a simulator's truth); without it, `heading` as for the parallel
    board; without either, the tilt-compensated compass. With speed="accelerometer" the specific
    force is rotated into the navigation frame, gravity removed (DIGEST error 4), and projected on
    the horizontal travel direction (needs `attitude`).
    """

    name = "free-heading"  # its --method name

    def _heading(self, recording, heading, attitude):
        o = self.options
        if attitude is None:
            return resolve_heading(recording, heading, o.forward_axis, float(np.radians(o.declination_deg)),
                                         o.tilt_window_s, self.name)
        if heading is not None:
            raise NavinterpError(f"{self.name}: give either `attitude` or `heading`, not both")
        q = np.asarray(attitude, dtype=float)
        if q.shape != (len(recording), 4):
            raise NavinterpError(f"{self.name}: attitude must have shape ({len(recording)}, 4), got {q.shape}")
        return heading_from_attitude(q, o.forward_axis), "heading from the given attitude (travel axis projected " \
                                                         "on the horizontal)"

    def _along_track(self, recording, attitude):
        if attitude is None:
            raise NavinterpError(f"{self.name}: speed='accelerometer' on a free-moving board needs `attitude`")
        from scipy.spatial.transform import Rotation

        q = np.asarray(attitude, dtype=float)
        f_n = Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply(recording["accelerometer"].data)
        a_n = f_n + np.array([0.0, 0.0, -9.80665])
        psi = heading_from_attitude(q, self.options.forward_axis)
        return a_n[:, 0] * np.cos(psi) + a_n[:, 1] * np.sin(psi)


__all__ = ["FreeHeadingIntegration", "HeadingIntegration", "HeadingOptions", "step_activity"]
