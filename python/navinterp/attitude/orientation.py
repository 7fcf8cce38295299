"""`orient`, the orientation stage on a Recording: static-start gyro offset → initial attitude
(TRIAD) → a gyro-only pass → magnetic disturbance detection → the filter (or, offline, the
forward–backward smoother) with the magnetometer ignored where it is disturbed.

Attitudes are quaternions (w, x, y, z) **body → ENU**; offsets rad/s in the body frame.
"""

from __future__ import annotations

import numpy as np

from ..errors import NavinterpError
from ..model import Recording
from .disturbance import detect_magnetic_disturbance
from .filter import AttitudeEstimate, attitude_filter
from .options import FilterOptions
from .realtime import RealtimeOptions, realtime_attitude
from .smoother import SmootherOptions, smooth_attitude
from .tilt import rest_at_start, static_gyro_offset, tilt_quaternion, triad

__all__ = ["orient"]


def orient(recording: Recording, *, use_magnetometer: bool | None = None, detect_disturbances: bool = True,
           options: FilterOptions | None = None, rest_seconds: float | None = None,
           static_offset: bool = True, disturbance_options: dict | None = None, smooth: bool = False,
           smoother_options: SmootherOptions | None = None, realtime: bool | None = None,
           realtime_options: RealtimeOptions | None = None) -> AttitudeEstimate:
    """The attitude (body → ENU) of a recording with accelerometer and gyroscope (and, if
    `use_magnetometer`, magnetometer) channels. `use_magnetometer` None: the magnetometer where the
    recording has one, the gyro's heading relative to the start where it has none (a note says so).

    Without `smooth` and with `realtime` (None, the default, means True unless complementary-filter
    `options` are given): the real-time filter
    (`navinterp.attitude.realtime`), causal throughout — initial attitude from the first sample,
    gyro offset from 0 and learned at rest and in motion, magnetic disturbances rejected on line
    (`detect_disturbances=False` turns the rejection off); steps 1–4 below do not apply
    (`rest_seconds`, `static_offset`, `disturbance_options` and `options` are not used).
    `realtime=False` runs the older complementary filter (`options`) with steps 1–4:

    1. Gyro offset: the mean rate over the initial rest (the first `rest_seconds`, or detected);
       none found (or `static_offset=False`) → 0 and the filter must find it.
    2. Initial attitude: TRIAD of the mean specific force and field over the rest (the first 0.2 s
       without rest); without magnetometer: tilt from gravity, yaw 0 (headings relative to the start).
    3. With magnetometer and `detect_disturbances`: a gyro-only pass gives the reference for
       `detect_magnetic_disturbance(**disturbance_options)`; its mask sets the magnetometer weight to
       0 there.
    4. The filter with the magnetometer weights — or, with `smooth` (offline: the whole recording),
       `smooth_attitude`: still periods trusted fully for tilt, gyro offsets re-estimated at each,
       forward and backward passes blended (`navinterp.attitude.smoother`). `est.bias` is then the
       interpolated offset, `est.acc_weight` 1 on still samples and `kp_acc`-weighted elsewhere.
       The smoother integrates the trapezoid of two rate samples (rates sampled at instants); where
       each rate sample is the mean over the interval it ends (`SmootherOptions.rate_timing`, or
       else the recording's metadata `rate_timing`, "interval-end"), the rates are shifted half a
       sample earlier first.
    """
    o = options or FilterOptions()
    for name in ("accelerometer", "gyroscope"):
        if name not in recording:
            raise NavinterpError(f"orient needs a {name} channel; the recording has {sorted(recording.channels)}")
    if recording["gyroscope"].unit != "rad/s":
        raise NavinterpError(f"orient needs the gyroscope in rad/s, got {recording['gyroscope'].unit}")
    if recording["accelerometer"].unit != "m/s^2":
        raise NavinterpError(f"orient needs the accelerometer in m/s^2, got {recording['accelerometer'].unit}")
    t = recording.t
    w = recording["gyroscope"].data
    a = recording["accelerometer"].data
    m = None
    if realtime is None:
        realtime = options is None
    if use_magnetometer is None and realtime and not smooth:
        use_magnetometer = "magnetometer" in recording
    if realtime and not smooth:
        return _orient_realtime(t, w, a, recording["magnetometer"].data if use_magnetometer and "magnetometer"
                                in recording else None, use_magnetometer, detect_disturbances,
                                realtime_options or RealtimeOptions())
    if use_magnetometer is None:
        use_magnetometer = "magnetometer" in recording
    if use_magnetometer:
        if "magnetometer" not in recording:
            raise NavinterpError("use_magnetometer=True but the recording has no magnetometer channel")
        m = recording["magnetometer"].data
    notes = []
    n_rest = (int(np.searchsorted(t, t[0] + rest_seconds, side="right")) if rest_seconds is not None
              else rest_at_start(t, w, a))
    offset = None
    b0 = np.zeros(3)
    if n_rest >= 10 and static_offset:
        offset = static_gyro_offset(t[:n_rest], w[:n_rest], a[:n_rest], seconds=np.inf)
        b0 = offset.offset
        notes.append(f"initial rest {t[n_rest - 1] - t[0]:.2f} s: gyro offset {np.round(b0, 5).tolist()} rad/s "
                     f"(± {np.round(offset.standard_error, 5).tolist()})")
    else:
        notes.append("no static offset: the gyro offset starts at 0 and is estimated by the filter")
    k = max(n_rest, int(np.searchsorted(t, t[0] + 0.2)), 1)
    a0 = a[:k].mean(axis=0)
    q_tilt0 = tilt_quaternion(a0)[0]
    disturbance = None
    weight = None
    if m is not None:
        m0 = m[:k].mean(axis=0)
        q0 = triad(a0, m0, o.declination_deg)[0]
        if detect_disturbances:
            gyro_only = attitude_filter(t, w, a, None, q0=q0, b0=b0, options=o)
            disturbance = detect_magnetic_disturbance(t, m, gyro_only.q, **(disturbance_options or {}))
            weight = np.where(disturbance.mask, 0.0, 1.0)
            if disturbance.mask.any():
                notes.append(f"magnetometer ignored on {100 * disturbance.fraction:.1f} % of samples (disturbed)")
    else:
        q0 = q_tilt0
        notes.append("no magnetometer: heading from the gyro alone, relative to the start (yaw 0 at t[0])")
    if smooth:
        so = smoother_options or SmootherOptions()
        timing = so.rate_timing or recording.metadata.get("rate_timing", "instant")
        if timing not in ("instant", "interval-end"):
            raise NavinterpError(f"rate_timing must be 'instant' or 'interval-end', got {timing!r}")
        w_s = _rate_sample_timing(w) if timing == "interval-end" else w
        sm = smooth_attitude(t, w_s, a, m, mag_weight=weight, q0=q0, b0=b0, filter_options=o, options=so)
        wa = np.where(sm.acc_still, 1.0, 1.0 if so.kp_acc > 0 else 0.0)
        est = AttitudeEstimate(t, sm.q, sm.bias_forward, wa, weight if m is not None else None)
        est.smoothed = sm
        notes.append(f"smoothed forward-backward: {len(sm.offset_knots)} still periods re-estimate the gyro offset, "
                     f"{100 * sm.acc_still.mean():.0f} % of samples trust the accelerometer fully")
    else:
        est = attitude_filter(t, w, a, m, mag_weight=weight, q0=q0, b0=b0, options=o)
    est.disturbance = disturbance
    est.initial_offset = offset
    est.notes = notes
    return est


def _orient_realtime(t, w, a, m, use_magnetometer, detect_disturbances, o: RealtimeOptions) -> AttitudeEstimate:
    if use_magnetometer and m is None:
        raise NavinterpError("use_magnetometer=True but the recording has no magnetometer channel")
    if m is not None and not detect_disturbances:
        # tolerances so wide that no field is ever rejected
        from dataclasses import replace

        o = replace(o, mag_norm_tol=1e9, mag_dip_tol_deg=1e9)
    est = realtime_attitude(t, w, a, m, options=o)
    notes = ["real-time filter: causal, initial attitude from the first sample, gyro offset from 0 "
             f"(learned at rest on {100 * est.rest.mean():.0f} % of samples and in motion)"]
    if m is None:
        notes.append("no magnetometer: heading from the gyro alone, relative to the start (yaw 0 at t[0])")
    elif est.mag_weight is not None and (est.mag_weight == 0).any():
        notes.append(f"magnetometer not used on {100 * (est.mag_weight == 0).mean():.1f} % of samples "
                     "(disturbed field, detected on line)")
    est.notes = notes
    return est


def _rate_sample_timing(w: np.ndarray) -> np.ndarray:
    """The rates as the smoother's trapezoid should see them when each rate sample is the mean
    rate over the interval it ends (`rate_timing="interval-end"`: the real-time filter's
    convention, and VQF's; the BROAD reader declares it): shifted half a
    sample earlier, w'_k = (w_k + w_{k+1})/2, so that the trapezoid over [t_k, t_{k+1}] is centred
    on w_{k+1}. On BROAD's 1400 °/s rotations (trial 07) the unshifted trapezoid, half a sample
    late, scores markedly worse."""
    out = np.empty_like(w)
    np.add(w[:-1], w[1:], out=out[:-1])  # in place: no temporaries
    out[:-1] *= 0.5
    out[-1] = w[-1]
    return out
