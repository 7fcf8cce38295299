"""Truth trajectories with exact derivatives: position, velocity, acceleration (ENU, m, m/s, m/s²),
attitude (quaternion w, x, y, z, body → ENU) and body-frame angular rate (rad/s) at any times.

A trajectory is a list of *legs*: each leg moves along a `Path` (a curve parametrised by horizontal
arc length s, with analytic heading and height) with an along-track profile s(t). Between legs the
body stands still and turns in place (the thesis test turns round at x = 10 m). A `Motion` adds what
the carrier does: step bounce and hand wobble (walking, running), stance phases (foot-mounted),
grade pitch (car). Every quantity is a `Jet`, so velocity and acceleration are exact derivatives.

Attitude convention: R_nb = Rz(yaw)·Ry(pitch)·Rx(roll) maps body vectors into ENU; yaw from east
towards north (counter-clockwise seen from above), pitch about body y (left) — positive pitch lowers
the nose (x towards −z) — and roll about body x (forward). Body frame: x forward, y left, z up
(boards/thesis.toml). Flat, non-rotating Earth.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np
from numpy.polynomial import Polynomial
from scipy.integrate import cumulative_trapezoid
from scipy.interpolate import make_interp_spline
from scipy.spatial.transform import Rotation

from . import jet as J
from .jet import Jet

GRAVITY = 9.80665  # m/s², standard gravity (flat Earth: the same everywhere)
G_ENU = np.array([0.0, 0.0, -GRAVITY])


# --- paths ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Ramp:
    """A quantity q(s) that grows by `total` at a constant rate total/length over [s0, s0 + length],
    its rate switched on and off by smoothsteps `smooth` long (so q′ is continuous): a bend
    (total = turn in rad, + = left) or a climb (total = rise in m)."""

    s0: float
    length: float
    total: float
    smooth: float

    def eval(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b, r = self.s0 - 0.5 * self.smooth, self.s0 + self.length - 0.5 * self.smooth, self.smooth
        k = self.total / self.length
        f = k * (J.smoothstep_integral(s, a, a + r) - J.smoothstep_integral(s, b, b + r))
        sa, sb = J.smoothstep(s, a, a + r), J.smoothstep(s, b, b + r)
        return f, k * (sa[0] - sb[0]), k * (sa[1] - sb[1])


class Path:
    """A curve in ENU by horizontal arc length s ∈ [0, length] (m): heading ψ(s) (rad from east) and
    height z(s) from analytic `Ramp`s or splines; x, y integrate (cos ψ, sin ψ) on a 1 cm grid (ds
    chosen so that the quadrature error, ~ds²κ, is far below a millimetre) and are kept as
    quintic splines, so x, y, their first and second s-derivatives are smooth."""

    def __init__(self, length: float, start=(0.0, 0.0, 0.0), heading: float = 0.0,
                 bends: Sequence[Ramp] = (), climbs: Sequence[Ramp] = (),
                 heading_spline=None, z_spline=None):
        self.length = float(length)
        self.start = np.asarray(start, dtype=np.float64)
        self.heading0 = float(heading)
        self.bends, self.climbs = tuple(bends), tuple(climbs)
        self._hs, self._zs = heading_spline, z_spline
        n = int(min(max(2001, self.length / 0.01), 400_001))
        sg = np.linspace(0.0, self.length, n)
        psi = self.heading(sg)[0]
        x = self.start[0] + cumulative_trapezoid(np.cos(psi), sg, initial=0.0)
        y = self.start[1] + cumulative_trapezoid(np.sin(psi), sg, initial=0.0)
        if self.length == 0:
            x, y = np.full(n, self.start[0]), np.full(n, self.start[1])
        sx = make_interp_spline(sg, np.column_stack([x, y]), k=5) if self.length > 0 else None
        self._xy = (sx, sx.derivative(1), sx.derivative(2)) if sx is not None else None

    @classmethod
    def line(cls, length: float, start=(0.0, 0.0, 0.0), heading: float = 0.0, rise: float = 0.0,
             smooth: float = 0.5) -> Path:
        """A straight line; `rise` (m) climbed at constant slope (stairs), eased in over `smooth` m."""
        climbs = (Ramp(0.5 * smooth, length - smooth, rise, smooth),) if rise else ()
        return cls(length, start, heading, climbs=climbs)

    @classmethod
    def through(cls, waypoints: np.ndarray, start_heading: float | None = None) -> Path:
        """A smooth free path through ENU waypoints (K, 3): a cubic spline in chord length, whose
        heading and height are refitted as quintic splines of arc length."""
        w = np.asarray(waypoints, dtype=np.float64)
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1))])
        c = make_interp_spline(u, w, k=3, bc_type="natural")
        ug = np.linspace(0, u[-1], 20_001)
        d = c.derivative(1)(ug)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(c(ug)[:, 0]), np.diff(c(ug)[:, 1])))])
        psi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        hs = make_interp_spline(s, psi, k=5)
        zs = make_interp_spline(s, c(ug)[:, 2], k=5)
        return cls(s[-1], w[0], psi[0], heading_spline=hs, z_spline=zs)

    def heading(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._hs is not None:
            return self._hs(s), self._hs.derivative(1)(s), self._hs.derivative(2)(s)
        out = [np.full(np.shape(s), self.heading0), np.zeros(np.shape(s)), np.zeros(np.shape(s))]
        for b in self.bends:
            for k, f in enumerate(b.eval(s)):
                out[k] = out[k] + f
        return out[0], out[1], out[2]

    def height(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._zs is not None:
            return self._zs(s), self._zs.derivative(1)(s), self._zs.derivative(2)(s)
        out = [np.full(np.shape(s), self.start[2]), np.zeros(np.shape(s)), np.zeros(np.shape(s))]
        for c in self.climbs:
            for k, f in enumerate(c.eval(s)):
                out[k] = out[k] + f
        return out[0], out[1], out[2]

    def end(self) -> np.ndarray:
        s = np.array([self.length])
        xy = self._xy[0](s)[0] if self._xy else self.start[:2]
        return np.array([xy[0], xy[1], self.height(s)[0][0]])

    def start_heading(self) -> float:
        return float(self.heading(np.array([0.0]))[0][0])

    def end_heading(self) -> float:
        return float(self.heading(np.array([self.length]))[0][0])

    def position(self, s: Jet) -> Jet:
        if self._xy is None:
            return Jet.const(self.start, len(s.v))
        xy = J.compose(tuple(f(s.v) for f in self._xy), s)
        z = J.compose(self.height(s.v), s)
        return Jet(np.column_stack([xy.v, z.v]), np.column_stack([xy.d1, z.d1]), np.column_stack([xy.d2, z.d2]))


# --- along-track profiles -------------------------------------------------------------------


Profile = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def trapezoid(length: float, t0: float, t1: float, ramp: float) -> Profile:
    """Rest → cruise → rest covering `length` m in [t0, t1] s; speed eased in and out over `ramp` s
    by the septic smoothstep (cruise speed length/(t1 − t0 − ramp)). Returns s, ṡ, s̈, s⃛."""
    if t1 - t0 < 2 * ramp:
        raise ValueError(f"a leg of {t1 - t0} s cannot ramp up and down in {ramp} s each")
    speed = length / (t1 - t0 - ramp)

    def profile(t):
        a, b = J.smoothstep(t, t0, t0 + ramp), J.smoothstep(t, t1 - ramp, t1)
        s = speed * (J.smoothstep_integral(t, t0, t0 + ramp) - J.smoothstep_integral(t, t1 - ramp, t1))
        return s, speed * (a[0] - b[0]), speed * (a[1] - b[1]), speed * (a[2] - b[2])

    profile.cruise_speed = speed  # type: ignore[attr-defined]
    return profile


def strides(length: float, t0: float, t1: float, stride_time: float, swing_fraction: float) -> Profile:
    """Foot-mounted walking: the foot moves only during the swing (the first `swing_fraction` of each
    stride of `stride_time` s), by equal strides; velocity is exactly zero during stance."""
    n = max(1, round((t1 - t0) / stride_time))
    stride, swing = length / n, swing_fraction * stride_time
    starts = t0 + stride_time * np.arange(n) + 0.5 * (1 - swing_fraction) * stride_time

    def profile(t):
        out = [np.zeros_like(t) for _ in range(4)]
        for s0 in starts:
            for k, f in enumerate(J.smoothstep(t, s0, s0 + swing)):
                out[k] += stride * f
        return tuple(out)

    profile.cruise_speed = stride / stride_time  # type: ignore[attr-defined]
    profile.swing_starts, profile.swing = starts, swing  # type: ignore[attr-defined]
    return profile


@dataclass
class Leg:
    """Motion along `path` within [t0, t1] by `profile` (which must cover path.length). The body's
    yaw is the path heading plus `yaw_offset` (rad): π for a trolley pulled backwards."""

    path: Path
    t0: float
    t1: float
    profile: Profile
    yaw_offset: float = 0.0


# --- carrier motion ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Motion:
    """What the carrier adds on top of the path. Amplitudes of oscillations are acceleration
    amplitudes (m/s²) or angles (rad); all scale with the normalised speed (0 at rest), so that
    standing still is still. Defaults: a trolley (nothing added)."""

    kind: str = "trolley"
    step_frequency: float = 2.0  # Hz; walking cadence ~2 steps/s (typical adult)
    forward_acc: float = 0.0  # m/s² amplitude at the step frequency
    vertical_acc: float = 0.0  # m/s² amplitude at the step frequency
    lateral_acc: float = 0.0  # m/s² amplitude at half the step frequency (sway left/right foot)
    pitch_wobble: float = 0.0  # rad amplitude at the step frequency (hand tilt with the steps)
    roll_wobble: float = 0.0  # rad amplitude at half the step frequency
    yaw_wobble: float = 0.0  # rad amplitude at half the step frequency
    tilt_drift: float = 0.0  # rad amplitude of a slow hand tilt (pitch and roll), also at rest
    tilt_drift_period: float = 60.0  # s; "a few degrees over tens of seconds"
    foot_lift: float = 0.0  # m, peak foot clearance in a swing (foot-mounted)
    foot_pitch: float = 0.0  # rad, peak foot pitch in a swing (foot-mounted)
    follow_grade: bool = False  # car: pitch follows the road grade
    # a phone carried while walking (navinterp.sim.presets walker presets): swinging in the hand or
    # in a trouser pocket swings once per stride, at half the step frequency
    swing_pitch: float = 0.0  # rad amplitude of the arm's or thigh's swing (pitch)
    swing_reach: float = 0.0  # m amplitude of the phone's forward-backward excursion with the swing
    mount_yaw: float = 0.0  # rad: the phone's x axis turned from the direction of travel (a pocket)
    mount_roll: float = 0.0  # rad: the phone rolled about its x axis (on its side in a pocket)


def walking(**kw) -> Motion:
    """Board held in the hand while walking (thesis test). Defaults assumed from typical hand-held
    walking recordings: ±2 m/s² vertical and ±1 m/s² forward at the 2 Hz cadence, ±0.5 m/s² sway,
    ±2° pitch / ±1.5° roll wobble, and a 3° slow tilt drift over a minute."""
    p = dict(kind="walk", step_frequency=2.0, forward_acc=1.0, vertical_acc=2.0, lateral_acc=0.5,
             pitch_wobble=np.radians(2.0), roll_wobble=np.radians(1.5), yaw_wobble=np.radians(1.0),
             tilt_drift=np.radians(3.0), tilt_drift_period=60.0)
    p.update(kw)
    return Motion(**p)


def running(**kw) -> Motion:
    """Board in the hand while running: cadence 2.8 Hz, ±9 m/s² vertical (about 1 g), ±3 m/s² forward."""
    p = dict(kind="run", step_frequency=2.8, forward_acc=3.0, vertical_acc=9.0, lateral_acc=1.5,
             pitch_wobble=np.radians(4.0), roll_wobble=np.radians(3.0), yaw_wobble=np.radians(2.0),
             tilt_drift=np.radians(3.0), tilt_drift_period=45.0)
    p.update(kw)
    return Motion(**p)


def _unit_peak(p: Polynomial) -> Polynomial:
    return p / np.abs(p(np.linspace(0, 1, 2001))).max()


# Swing shapes in the swing phase τ ∈ [0, 1]: τ⁴(1−τ)⁴ makes the first three derivatives vanish at
# both ends (angular acceleration and jerk continuous), so that no kink degrades integration.
_BUMP = Polynomial([0, 1]) ** 4 * Polynomial([1, -1]) ** 4
_FOOT_LIFT = _unit_peak(_BUMP)  # 1 at mid-swing
_FOOT_PITCH = _unit_peak(_BUMP * Polynomial([1, -2]))  # toe-off lobe, then heel-strike lobe


# --- the trajectory ---------------------------------------------------------------------------


@dataclass
class TruthState:
    """The truth at times t: ENU position p, velocity v, acceleration a; attitude q (w, x, y, z,
    body → ENU) and Euler angles (yaw, pitch, roll; rad); body angular rate w_b (rad/s) and
    specific force f_b = R_bn·(a − g_n) (m/s²)."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q: np.ndarray
    euler: np.ndarray
    w_b: np.ndarray
    f_b: np.ndarray

    @property
    def rotation(self) -> Rotation:
        return Rotation.from_quat(self.q, scalar_first=True)


@dataclass
class Trajectory:
    """Legs (moving) with standing and turning in place between them, over [0, duration] s."""

    name: str
    legs: list[Leg]
    duration: float
    motion: Motion = field(default_factory=Motion)

    def _base(self, t: np.ndarray):
        n = t.size
        pos, yaw = Jet.const(np.zeros(3), n), Jet.const(0.0, n)
        env = Jet.const(0.0, n)
        grade = Jet.const(0.0, n)
        swing = np.zeros((2, n))  # swing phase τ (0..1) and dτ/dt of the foot-mounted motion
        legs = self.legs
        # standing before the first, after the last and between legs (turning in place)
        h_first = legs[0].path.start_heading() + legs[0].yaw_offset
        edges = [(-np.inf, legs[0].t0, legs[0].path.start, h_first, h_first)]
        for a, b in pairwise(legs):
            edges.append((a.t1, b.t0, a.path.end(), a.path.end_heading() + a.yaw_offset,
                          b.path.start_heading() + b.yaw_offset))
        h_last = legs[-1].path.end_heading() + legs[-1].yaw_offset
        edges.append((legs[-1].t1, np.inf, legs[-1].path.end(), h_last, h_last))
        for t0, t1, p_end, h0, h1 in edges:
            m = (t > t0) & (t < t1) if np.isfinite(t0) else t < t1
            if not m.any():
                continue
            pos.v[m] = p_end
            if h1 != h0:
                s0, s1, s2, _ = J.smoothstep(t[m], t0, t1)
                yaw.v[m], yaw.d1[m], yaw.d2[m] = h0 + (h1 - h0) * s0, (h1 - h0) * s1, (h1 - h0) * s2
            else:
                yaw.v[m] = h0
        for leg in legs:
            m = (t >= leg.t0) & (t <= leg.t1)
            if not m.any():
                continue
            s0, s1, s2, s3 = leg.profile(t[m])
            s = Jet(np.clip(s0, 0.0, leg.path.length), s1, s2)
            p = leg.path.position(s)
            h = J.compose(leg.path.heading(s.v), s) + leg.yaw_offset
            z = leg.path.height(s.v)
            gr = J.compose((z[1], z[2], np.zeros_like(z[2])), s)  # dz/ds (its d2 is not needed)
            for dst, src in ((pos, p), (yaw, h), (grade, gr)):
                dst.v[m], dst.d1[m], dst.d2[m] = src.v, src.d1, src.d2
            v = leg.profile.cruise_speed  # type: ignore[attr-defined]  # set by the profile makers
            env.v[m], env.d1[m], env.d2[m] = s1 / v, s2 / v, s3 / v
            if hasattr(leg.profile, "swing_starts"):
                for st in leg.profile.swing_starts:  # type: ignore[attr-defined]
                    w = leg.profile.swing  # type: ignore[attr-defined]
                    k = m & (t > st) & (t < st + w)
                    swing[0][k], swing[1][k] = (t[k] - st) / w, 1.0 / w
        return pos, yaw, env, grade, swing

    def state(self, t: np.ndarray) -> TruthState:
        t = np.asarray(t, dtype=np.float64)
        mo = self.motion
        pos, yaw, env, grade, swing = self._base(t)
        n = t.size
        zero = Jet.const(0.0, n)
        pitch, roll = zero, Jet.const(0.0, n)
        tt = Jet(t, np.ones(n), np.zeros(n))
        w = 2 * np.pi * mo.step_frequency
        if mo.kind in ("walk", "run"):
            ph = tt * w
            fwd = env * J.sin(ph) * (-mo.forward_acc / w**2)
            up = env * J.sin(ph + 0.5 * np.pi) * (-mo.vertical_acc / w**2)
            lat = env * J.sin(ph * 0.5) * (-mo.lateral_acc / (0.5 * w) ** 2)
            c, s = J.cos(yaw), J.sin(yaw)
            pos = pos + J.stack([fwd * c - lat * s, fwd * s + lat * c, up])
            pitch = env * J.sin(ph + 0.3) * mo.pitch_wobble
            roll = env * J.sin(ph * 0.5 + 0.7) * mo.roll_wobble
            yaw = yaw + env * J.sin(ph * 0.5 + 1.1) * mo.yaw_wobble
            if mo.swing_pitch or mo.swing_reach or mo.mount_yaw or mo.mount_roll:
                swing = env * J.sin(ph * 0.5)
                reach = swing * mo.swing_reach
                pos = pos + J.stack([reach * c, reach * s, zero])
                pitch = pitch + swing * mo.swing_pitch
                roll = roll + mo.mount_roll
                yaw = yaw + mo.mount_yaw
            wd = 2 * np.pi / mo.tilt_drift_period
            pitch = pitch + J.sin(tt * wd) * mo.tilt_drift
            roll = roll + J.sin(tt * (0.77 * wd)) * (0.7 * mo.tilt_drift)
        if mo.kind == "foot":
            tau, dtau = swing
            active = (tau > 0) & (tau < 1)
            lift = Jet(*(np.where(active, x, 0.0) for x in J.poly_of(_FOOT_LIFT, tau, dtau)))
            fp = Jet(*(np.where(active, x, 0.0) for x in J.poly_of(_FOOT_PITCH, tau, dtau)))
            pos = pos + J.stack([zero, zero, lift * mo.foot_lift])
            pitch = fp * mo.foot_pitch
        if mo.follow_grade:
            pitch = -J.arctan(grade)
        return self._assemble(t, pos, yaw, pitch, roll)

    @staticmethod
    def _assemble(t, pos: Jet, yaw: Jet, pitch: Jet, roll: Jet) -> TruthState:
        euler = np.column_stack([yaw.v, pitch.v, roll.v])
        rot = Rotation.from_euler("ZYX", euler)  # intrinsic: R = Rz(yaw)·Ry(pitch)·Rx(roll)
        sp, cp = np.sin(pitch.v), np.cos(pitch.v)
        sr, cr = np.sin(roll.v), np.cos(roll.v)
        # body rates from Euler rates for R = Rz·Ry·Rx (Ṙ = R·[ω_b]×)
        w_b = np.column_stack([
            roll.d1 - yaw.d1 * sp,
            pitch.d1 * cr + yaw.d1 * sr * cp,
            -pitch.d1 * sr + yaw.d1 * cr * cp,
        ])
        f_b = rot.apply(pos.d2 - G_ENU, inverse=True)
        q = rot.as_quat(scalar_first=True)
        q[q[:, 0] < 0] *= -1  # one sign convention: w ≥ 0
        return TruthState(t, pos.v, pos.d1, pos.d2, q, euler, w_b, f_b)
