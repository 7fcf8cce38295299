"""The gyro-aided attitude filter for a free-moving board, on arrays (`attitude_filter`);
`navinterp.attitude.orientation.orient` runs it (or the smoother) on a Recording.

The per-sample recursion is in the Rust core (`navinterp_core::attitude::filter`, an explicit
complementary filter on SO(3) with gyro-offset estimation — see its module text for the equations
and why a complementary filter rather than a Kalman filter). Output attitudes are quaternions
(w, x, y, z) **body → ENU**; offsets are rad/s in the body frame (true rate ≈ measured − offset).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _core
from .disturbance import MagneticDisturbance
from .options import FilterOptions, contiguous_inputs
from .smoother import Smoothed
from .tilt import GyroOffset, tilt_quaternion, triad

__all__ = ["AttitudeEstimate", "FilterOptions", "attitude_filter", "contiguous_inputs"]


@dataclass
class AttitudeEstimate:
    """`q` (N, 4) body → ENU; `bias` (N, 3) estimated gyro offset, rad/s, body; `acc_weight` (N)
    the accelerometer weight applied; `mag_weight` (N) the magnetometer weight applied (None
    without magnetometer); `disturbance` the detector's result (None when not run);
    `initial_offset` the static-start offset estimate (None without a rest at the start);
    `smoothed` the smoother's passes and masks (None without `smooth`); `rest` (N, bool) the real-time
    filter's rest detection (None for the other estimators)."""

    t: np.ndarray
    q: np.ndarray
    bias: np.ndarray
    acc_weight: np.ndarray
    mag_weight: np.ndarray | None = None
    disturbance: MagneticDisturbance | None = None
    initial_offset: GyroOffset | None = None
    notes: list[str] = field(default_factory=list)
    smoothed: Smoothed | None = None
    rest: np.ndarray | None = None


def attitude_filter(t, gyro, accel, mag=None, *, mag_weight=None, q0=None, b0=None,
                    options: FilterOptions | None = None) -> AttitudeEstimate:
    """Run the filter on arrays: `t` (N, s), `gyro` (N, 3, rad/s), `accel` (N, 3, m/s²), `mag`
    (N, 3, any unit) or None (heading from the gyro alone, relative to q0's), `mag_weight` (N,
    0..1) or None, `q0` (4, body → ENU; default: tilt from the first accelerometer sample, yaw 0 —
    TRIAD of the first sample when `mag` is given), `b0` (3, rad/s; default 0)."""
    o = options or FilterOptions()
    t, gyro, accel, mag, mag_weight = contiguous_inputs(t, gyro, accel, mag, mag_weight)
    if q0 is None:
        q0 = (triad(accel[:1], mag[:1], o.declination_deg) if mag is not None else tilt_quaternion(accel[:1]))[0]
    b0 = np.zeros(3) if b0 is None else np.asarray(b0, dtype=np.float64)
    q, bias, wa = _core.attitude_filter(
        t, gyro, accel, mag, mag_weight, [float(v) for v in q0], [float(v) for v in b0],
        kp_acc=o.kp_acc, kp_mag=o.kp_mag, ki_acc=o.ki_acc, ki_mag=o.ki_mag, acc_tolerance=o.acc_tolerance,
        gravity=o.gravity, declination=float(np.radians(o.declination_deg)), bias_limit=o.bias_limit,
        min_horizontal=o.min_horizontal)
    return AttitudeEstimate(t, q, bias, wa, mag_weight if mag is not None else None)


def __getattr__(name: str):
    # `orient` lived here before it got its own module; resolved on use, so that importing this
    # module never imports `orientation` (which imports this one)
    if name == "orient":
        from .orientation import orient

        return orient
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
