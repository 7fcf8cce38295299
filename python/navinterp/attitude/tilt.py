"""Attitude from vector observations, vectorised: tilt from gravity, TRIAD (gravity + magnetic
field), the static-start gyro offset, and attitude error measures.

Frames and conventions (as in `navinterp_core::nav`): body = the board's sensor axes; navigation
ENU (x east, y north, z up). Quaternions are Hamilton, scalar first (w, x, y, z), attitude
**body → ENU** (q rotates body-frame coordinates into ENU). Euler angles are those of the
simulator: R_nb = Rz(yaw)·Ry(pitch)·Rx(roll); yaw is the ENU angle of the body x axis,
counter-clockwise from east (a compass heading clockwise from north is 90° − yaw); positive pitch
lowers the nose (body x down). At rest the accelerometer reads the specific force +g·up, i.e.
(0, 0, +9.80665) m/s² on a level board.

Two vectors fix all three rotation degrees of freedom; one vector fixes two (DIGEST error 5): tilt
needs gravity, heading needs gravity *and* the field. Nothing here uses atan(x/z) "rotation angles".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import NavinterpError
from .heading import roll_pitch  # φ = atan2(f_y, f_z), θ = atan2(−f_x, √(f_y² + f_z²)): exact, not atan(x/z)

G = 9.80665  # m/s², standard gravity


def _rows3(a, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1 and a.shape == (3,):
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise NavinterpError(f"{what} must have shape (N, 3), got {a.shape}")
    return a


def _unit(a: np.ndarray, what: str) -> np.ndarray:
    n = np.linalg.norm(a, axis=1, keepdims=True)
    bad = np.flatnonzero(~(n[:, 0] > 0) | ~np.isfinite(n[:, 0]))
    if bad.size:
        raise NavinterpError(f"{what} is zero or not finite at sample {bad[0]} ({bad.size} samples in all)")
    return a / n


def to_rotation(q: np.ndarray) -> Rotation:
    """scipy Rotation (body → ENU) of quaternions (N, 4) or (4,) given scalar first (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    return Rotation.from_quat(q[..., [1, 2, 3, 0]])


def from_rotation(r: Rotation) -> np.ndarray:
    """Quaternions scalar first (w, x, y, z), w ≥ 0, of a scipy Rotation."""
    q = np.atleast_2d(r.as_quat())[:, [3, 0, 1, 2]]
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def low_pass(t, x, time_constant: float) -> np.ndarray:
    """Zero-phase first-order low pass (s) of samples x (N, …) on times t, vectorised through
    scipy.signal.filtfilt at the median sample rate (the effective time constant is about √2·τ for
    the forward-backward pass)."""
    from scipy.signal import butter, filtfilt

    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if time_constant <= 0:
        return x.copy()
    dt = float(np.median(np.diff(t)))
    fc = 1.0 / (2 * np.pi * time_constant)
    wn = min(fc * 2 * dt, 0.99)
    b, a = butter(1, wn)
    if len(x) <= 3 * max(len(a), len(b)):
        return x.copy()
    return filtfilt(b, a, x, axis=0)


def tilt_quaternion(accel, yaw=0.0) -> np.ndarray:
    """Attitude (N, 4) body → ENU with roll and pitch from gravity and the given yaw (rad, ENU,
    counter-clockwise from east; scalar or (N,)). Heading from gravity alone is undetermined: yaw
    is whatever the caller says (0 = body x east)."""
    roll, pitch = roll_pitch(_rows3(accel, "accelerometer"))
    yaw = np.broadcast_to(np.asarray(yaw, dtype=np.float64), roll.shape)
    return from_rotation(Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])))


def triad(accel, mag, declination_deg: float = 0.0) -> np.ndarray:
    """TRIAD: the attitude (N, 4) body → ENU from gravity and the magnetic field per sample.

    Body frame: up u_b = f/|f| (the specific force at rest), magnetic east e_b = m × u / |m × u|,
    magnetic north n_b = u × e (the horizontal part of the field). Their rows form the matrix body
    → magnetic ENU; the declination δ (° east of true north) turns it into true ENU:
    R_nb = Rz(−δ)·[e_b; n_b; u_b]. Gravity is the primary vector (it fixes the tilt exactly); the
    field supplies only the heading, so its inclination (dip) is not needed. Units of accel and
    mag are free (directions only). Raises where the field is parallel to gravity.
    """
    f = _unit(_rows3(accel, "accelerometer"), "accelerometer")
    m = _rows3(mag, "magnetometer")
    if len(m) != len(f):
        raise NavinterpError(f"magnetometer has {len(m)} samples, accelerometer {len(f)}")
    e = np.cross(m, f)
    en = np.linalg.norm(e, axis=1)
    mn = np.linalg.norm(m, axis=1)
    bad = np.flatnonzero(~(en > 1e-6 * mn))
    if bad.size:
        raise NavinterpError(f"magnetic field parallel to gravity (or zero) at sample {bad[0]}: no heading")
    e /= en[:, None]
    n = np.cross(f, e)
    r_mag = np.stack([e, n, f], axis=1)  # rows: body → magnetic ENU
    r = Rotation.from_euler("z", -np.radians(declination_deg)) * Rotation.from_matrix(r_mag)
    return from_rotation(r)


def yaw(q) -> np.ndarray:
    """Yaw (rad, ENU, counter-clockwise from east, in (−π, π]) of attitudes body → ENU."""
    return to_rotation(q).as_euler("ZYX")[..., 0]


def up_in_body(q) -> np.ndarray:
    """ENU up (0, 0, 1) in body coordinates, (N, 3): the direction the accelerometer reads at rest."""
    return to_rotation(q).inv().apply([0.0, 0.0, 1.0])


def wrap(angle) -> np.ndarray:
    """Angles (rad) wrapped to [−π, π)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


@dataclass
class AttitudeErrors:
    """Per-sample errors (degrees) of an estimate against a reference: `tilt` the angle between
    the two up directions (heading-free), `heading` the signed yaw difference (estimate − reference,
    wrapped), `total` the full rotation angle. NaN where the reference is NaN."""

    tilt: np.ndarray
    heading: np.ndarray
    total: np.ndarray

    def summary(self, mask=None) -> dict[str, float]:
        """Max and RMS of |tilt| and |heading| (degrees) over finite samples (and `mask`)."""
        out = {}
        for name in ("tilt", "heading", "total"):
            v = getattr(self, name)
            keep = np.isfinite(v) if mask is None else np.isfinite(v) & mask
            v = np.abs(v[keep])
            out[f"{name}_max_deg"] = float(v.max()) if v.size else float("nan")
            out[f"{name}_rms_deg"] = float(np.sqrt(np.mean(v**2))) if v.size else float("nan")
        return out


def attitude_errors(q_est, q_ref, remove_heading_offset: bool = False) -> AttitudeErrors:
    """Errors of attitudes q_est against q_ref (both (N, 4), body → ENU). With
    `remove_heading_offset`, one constant heading offset (the circular mean of the yaw differences)
    is removed first — for references whose navigation frame has an arbitrary heading (optical
    motion capture)."""
    q_est = np.asarray(q_est, dtype=np.float64)
    q_ref = np.asarray(q_ref, dtype=np.float64)
    if q_est.shape != q_ref.shape or q_est.shape[-1] != 4:
        raise NavinterpError(f"quaternion shapes differ or are not (N, 4): {q_est.shape}, {q_ref.shape}")
    ok = np.all(np.isfinite(q_ref), axis=1) & np.all(np.isfinite(q_est), axis=1)
    n = len(q_ref)
    tilt = np.full(n, np.nan)
    heading = np.full(n, np.nan)
    total = np.full(n, np.nan)
    if ok.any():
        re, rr = to_rotation(q_est[ok]), to_rotation(q_ref[ok])
        if remove_heading_offset:
            d = wrap(yaw(from_rotation(re)) - yaw(from_rotation(rr)))
            off = np.arctan2(np.sin(d).mean(), np.cos(d).mean())
            re = Rotation.from_euler("z", -off) * re
        ue, ur = re.inv().apply([0.0, 0.0, 1.0]), rr.inv().apply([0.0, 0.0, 1.0])
        tilt[ok] = np.degrees(np.arccos(np.clip(np.sum(ue * ur, axis=1), -1.0, 1.0)))
        heading[ok] = np.degrees(wrap(re.as_euler("ZYX")[:, 0] - rr.as_euler("ZYX")[:, 0]))
        total[ok] = np.degrees((re * rr.inv()).magnitude())
    return AttitudeErrors(tilt, heading, total)


@dataclass
class GyroOffset:
    """A static gyro offset estimate (rad/s, body): the mean rate over `n` rest samples from `t0`
    to `t1` (s), with its standard error (rad/s; std/√n, white noise assumed — quantization and
    slow hand drift make the true uncertainty somewhat larger) and the per-axis std of the rate."""

    offset: np.ndarray
    standard_error: np.ndarray
    std: np.ndarray
    n: int
    t0: float
    t1: float


def rest_at_start(t, gyro, accel, window_s: float = 0.25, gyro_std_max: float = 0.03,
                  accel_std_max: float = 0.2, max_seconds: float | None = None) -> int:
    """Number of samples of the initial rest period: consecutive windows of `window_s` seconds from
    the start whose per-axis gyro std (rad/s) stays below `gyro_std_max` and accelerometer norm std
    (m/s²) below `accel_std_max`. The rate's *mean* is free (it is the offset being sought). 0 when
    the recording does not start at rest."""
    # over whole arrays in the Rust core (`navinterp_core::attitude::rest`); the numpy loop it
    # replaced is the reference in tests/attitude/test_rest_port.py
    from .. import _core

    try:
        return int(_core.rest_at_start(np.ascontiguousarray(t, dtype=np.float64),
                                       np.ascontiguousarray(_rows3(gyro, "gyroscope")),
                                       np.ascontiguousarray(_rows3(accel, "accelerometer")), window_s=window_s,
                                       gyro_std_max=gyro_std_max, accel_std_max=accel_std_max,
                                       max_seconds=None if max_seconds is None else float(max_seconds)))
    except ValueError as e:
        raise NavinterpError(f"rest_at_start: {e}") from None


def static_gyro_offset(t, gyro, accel=None, seconds: float | None = None, correct_tilt: bool = True,
                       **rest_options) -> GyroOffset:
    """Gyro offset (rad/s, body) from the initial rest period: the first `seconds` if given, else
    the rest detected by `rest_at_start` (needs `accel`). Raises when there is no rest.

    The offset is the mean measured rate minus the true rate. At "rest" a hand-held board still
    tilts slowly; with `accel` (and `correct_tilt`), that tilt rate is seen by gravity and removed:
    the up direction u(t) = f/|f| in the body frame obeys du/dt = −ω × u, so the rate across u is
    ω⊥ = −u × du/dt, with du/dt the least-squares slope of u over the rest. (The rate about u —
    the heading rate — is invisible to gravity and taken as zero.) The standard error combines the
    mean's (std/√n) and the slope's."""
    t = np.asarray(t, dtype=np.float64)
    w = _rows3(gyro, "gyroscope")
    if seconds is not None:
        n = int(np.searchsorted(t, t[0] + seconds, side="right"))
    else:
        if accel is None:
            raise NavinterpError("static_gyro_offset needs `seconds` or the accelerometer to detect rest")
        n = rest_at_start(t, w, accel, **rest_options)
    if n < 10:
        raise NavinterpError(f"no initial rest period to estimate the gyro offset from ({n} samples); "
                             "pass `seconds` of a known rest, or estimate the offset in the filter")
    # over the arrays in the Rust core (`navinterp_core::attitude::rest::static_offset`); the numpy
    # formulation it replaced is the reference in tests/attitude/test_static_offset_port.py
    from .. import _core

    acc = None
    if accel is not None and correct_tilt:
        acc = np.ascontiguousarray(_rows3(accel, "accelerometer")[:n])
    try:
        offset, se, std = _core.static_offset(np.ascontiguousarray(t[:n]), np.ascontiguousarray(w[:n]), acc)
    except ValueError as e:
        raise NavinterpError(f"static_gyro_offset: {e}") from None
    return GyroOffset(np.array(offset), np.array(se), np.array(std), n, float(t[0]), float(t[n - 1]))
