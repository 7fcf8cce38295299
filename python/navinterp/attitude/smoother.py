"""Offline attitude for a whole recording: still-period detection, gyro offsets re-estimated at
every still period, and forward–backward smoothing of the complementary filter
(`navinterp_core::attitude::smoother`, Rust).

Frames: attitude quaternions (w, x, y, z) **body → ENU** (x east, y north, z up); offsets rad/s,
body frame (true rate ≈ measured − offset).

1. `still_masks`: `acc_still` where the std of |a| over a centred 0.5 s window is below
   0.1 m/s² (no linear acceleration: standing, or turning in place); `still` where in addition the
   rate's std (root of the summed per-axis variances) is below 0.04 rad/s.
2. `still_offsets`: per `still` segment of at least `min_still_s`, the tilt-corrected mean rate
   (`static_gyro_offset`: the hand's slow tilt seen by gravity is removed); the offset between
   segments is interpolated linearly in time (constant before the first / after the last). Done as
   a batch rather than by the filter's integral gain: a PI loop entering a short still period with
   a tilt error e₀ deposits ≈ k_i·e₀/k_p into its offset estimate.
3. The filter forward and backward with that offset, the accelerometer trusted fully (weight 1,
   gain `kp_still`) on `acc_still` samples and not at all while moving (`kp_acc` = 0: a walking
   hand's low-passed specific force is ~1.5° off the vertical), the magnetometer as in `orient`;
   the two passes blended by their expected error growth since the last still period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import NavinterpError
from .options import FilterOptions, contiguous_inputs
from .tilt import G, _rows3


@dataclass
class SmootherOptions:
    """Still detection (`window` s, `acc_std_max` m/s², `gyro_std_max` rad/s), the shortest still
    segment used for an offset (`min_still_s`, s), the tilt gain on still samples (`kp_still`,
    1/s), the accelerometer gain while moving (`kp_acc`, 1/s; 0 = gyro only), the blend's ε (s);
    `rate_timing` for `orient`: "instant" (rates sampled at t_k) or "interval-end" (each the mean
    over the interval it ends), None = the recording's metadata `rate_timing`, else "instant"."""

    window: float = 0.5
    acc_std_max: float = 0.1
    gyro_std_max: float = 0.04
    min_still_s: float = 0.3
    kp_still: float = 3.0
    kp_acc: float = 0.0
    eps: float = 0.5
    rate_timing: str | None = None


def still_masks(t, gyro, accel, options: SmootherOptions | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(acc_still, still) boolean arrays (N): see the module text."""
    o = options or SmootherOptions()
    return _core.still_masks(np.ascontiguousarray(t, dtype=np.float64),
                             np.ascontiguousarray(_rows3(gyro, "gyroscope")),
                             np.ascontiguousarray(_rows3(accel, "accelerometer")),
                             window=o.window, acc_std_max=o.acc_std_max, gyro_std_max=o.gyro_std_max)


def segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges of the runs of True in `mask`."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(d[::2].tolist(), d[1::2].tolist(), strict=True))


def still_offsets(t, gyro, accel, still, min_still_s: float = 0.3, fallback=None):
    """Per-sample gyro offset (N, 3, rad/s) interpolated between the tilt-corrected static offsets of
    the `still` segments (≥ `min_still_s`), and the list of (t_mid, offset) used. None (and []) when
    there is no such segment and no `fallback` (3,)."""
    t = np.ascontiguousarray(t, dtype=np.float64)
    # the segments' offsets (`static_gyro_offset`'s tilt-corrected mean) in the Rust core
    # (`navinterp_core::attitude::rest::still_offsets`); the per-segment numpy loop it replaced is
    # the reference in tests/attitude/test_rest_port.py
    try:
        tk, bk, per_sample = _core.still_offsets(t, np.ascontiguousarray(_rows3(gyro, "gyroscope")),
                                                 np.ascontiguousarray(_rows3(accel, "accelerometer")),
                                                 np.ascontiguousarray(still, dtype=bool), min_still_s=min_still_s)
    except ValueError as e:
        raise NavinterpError(f"still_offsets: {e}") from None
    knots = [(float(tm), bk[i]) for i, tm in enumerate(tk)]
    if not knots:
        return (None if fallback is None else np.tile(np.asarray(fallback, dtype=np.float64), (len(t), 1))), []
    # per_sample: numpy's interp of each axis between the knots, done in the same Rust call
    return per_sample, knots


@dataclass
class Smoothed:
    """`q` the smoothed attitude (N, 4, body → ENU); the two passes `q_forward`, `q_backward`; their
    offsets (N, 3, rad/s); `weight_backward` (N) the blend fraction; the masks and offset knots."""

    q: np.ndarray
    q_forward: np.ndarray
    q_backward: np.ndarray
    bias_forward: np.ndarray
    bias_backward: np.ndarray
    weight_backward: np.ndarray
    acc_still: np.ndarray
    still: np.ndarray
    offset_knots: list


def smooth_attitude(t, gyro, accel, mag=None, *, mag_weight=None, q0, b0=None, filter_options=None,
                    options: SmootherOptions | None = None) -> Smoothed:
    """Forward–backward smoothed attitude of arrays (units as `attitude_filter`); `q0` the initial
    attitude (body → ENU), `b0` the initial offset used when no still segment gives one;
    `filter_options` a `FilterOptions` (magnetometer gains, tolerance, declination)."""
    fo = filter_options or FilterOptions()
    o = options or SmootherOptions()
    t, gyro, accel, mag, mag_weight = contiguous_inputs(t, gyro, accel, mag, mag_weight)
    acc_still, still = still_masks(t, gyro, accel, o)
    b0 = np.zeros(3) if b0 is None else np.asarray(b0, dtype=np.float64)
    bias, knots = still_offsets(t, gyro, accel, still, o.min_still_s, fallback=b0)
    q, qf, qb, bf, bb, wb = _core.attitude_smoother(
        t, gyro, accel, mag, mag_weight, acc_still, np.ascontiguousarray(bias), [float(v) for v in q0],
        [float(v) for v in b0], kp_still=o.kp_still, eps=o.eps, kp_acc=o.kp_acc, kp_mag=fo.kp_mag, ki_acc=0.0,
        ki_mag=0.0, acc_tolerance=fo.acc_tolerance, gravity=fo.gravity or G,
        declination=float(np.radians(fo.declination_deg)), bias_limit=fo.bias_limit, min_horizontal=fo.min_horizontal)
    return Smoothed(q, qf, qb, bf, bb, wb, acc_still, still, knots)
