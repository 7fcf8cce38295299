"""The real-time (causal) attitude filter on arrays: each output sample depends on the samples
up to it only — what a forward or online use, and an extrapolation past the last fix, can have.

The recursion is in the Rust core (`navinterp_core::attitude::realtime`; its module text has the
equations): the specific force low-passed in the gyro-integrated frame (VQF's scheme, Laidig &
Seel, Information Fusion 91, 2023) so that linear accelerations average out instead of tilting the
estimate, a heading-only magnetometer correction with causal disturbance rejection (field norm and
dip against a learned reference), and the gyro offset estimated at rest (rest detection) and in
motion (from the tilt corrections). Attitudes are quaternions (w, x, y, z) **body → ENU**;
offsets rad/s, body frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from .options import contiguous_inputs
from .tilt import G, tilt_quaternion, triad

__all__ = ["RealtimeOptions", "realtime_attitude"]


@dataclass
class RealtimeOptions:
    """Time constants (s): `tau_acc` the specific force's low-pass (VQF's default 3 s),
    `tau_mag` the heading correction (VQF's default is 9 s; 20 s scored better on the BROAD trials
    in shared/datasets), `tau_bias` the offset estimate in motion (at rest: the window's mean rate
    less the slow tilt gravity saw), `tau_mag_ref` the reference field's low-pass. Rest: rate
    within `rest_gyro_deg_s` °/s and specific force within `rest_acc` m/s² of their 0.5 s low-pass
    for `rest_time` s (VQF's defaults). Disturbance: field norm off by `mag_norm_tol` (relative)
    or dip by `mag_dip_tol_deg` from the reference; a steady new field is accepted after
    `mag_new_time` s and `mag_new_min_turn_deg` of turning. `acc_tolerance` (m/s²) weights the
    tilt correction by how far the low-passed |a| is from `gravity`; `declination_deg` east of
    north; `bias_limit` rad/s."""

    tau_acc: float = 3.0
    tau_mag: float = 20.0
    tau_bias: float = 100.0
    gravity: float = G
    acc_tolerance: float = 1.0
    declination_deg: float = 0.0
    bias_limit: float = 0.2
    rest_gyro_deg_s: float = 2.0
    rest_acc: float = 0.5
    rest_time: float = 1.5
    mag_norm_tol: float = 0.1
    mag_dip_tol_deg: float = 10.0
    tau_mag_ref: float = 20.0
    mag_new_time: float = 20.0
    mag_new_min_turn_deg: float = 57.3
    min_horizontal: float = 0.05


def realtime_attitude(t, gyro, accel, mag=None, *, mag_weight=None, q0=None, b0=None,
                      options: RealtimeOptions | None = None):
    """Run the real-time filter: arrays as `attitude_filter` (`t` s, `gyro` rad/s, `accel` m/s²,
    `mag` any unit or None). `q0` default: TRIAD of the first sample (tilt of the first sample,
    yaw 0, without `mag`) — nothing later is looked at. `b0` default 0. Returns an
    `AttitudeEstimate` with `mag_weight` (1 where the heading was corrected, 0 where the field was
    disturbed or missing; None without `mag`) and `rest` (bool, rest detected)."""
    from .filter import AttitudeEstimate

    o = options or RealtimeOptions()
    t, gyro, accel, mag, mag_weight = contiguous_inputs(t, gyro, accel, mag, mag_weight)
    if q0 is None:
        q0 = (triad(accel[:1], mag[:1], o.declination_deg) if mag is not None else tilt_quaternion(accel[:1]))[0]
    b0 = np.zeros(3) if b0 is None else np.asarray(b0, dtype=np.float64)
    q, bias, wa, wm, rest = _core.attitude_realtime(
        t, gyro, accel, mag, mag_weight, [float(v) for v in q0], [float(v) for v in b0],
        tau_acc=o.tau_acc, tau_mag=o.tau_mag, tau_bias=o.tau_bias,
        gravity=o.gravity, acc_tolerance=o.acc_tolerance, declination=float(np.radians(o.declination_deg)),
        bias_limit=o.bias_limit, rest_gyro=float(np.radians(o.rest_gyro_deg_s)), rest_acc=o.rest_acc,
        rest_time=o.rest_time, mag_norm_tol=o.mag_norm_tol, mag_dip_tol=float(np.radians(o.mag_dip_tol_deg)),
        tau_mag_ref=o.tau_mag_ref, mag_new_time=o.mag_new_time,
        mag_new_min_turn=float(np.radians(o.mag_new_min_turn_deg)), min_horizontal=o.min_horizontal)
    est = AttitudeEstimate(t, q, bias, wa, wm if mag is not None else None)
    est.rest = rest
    return est
