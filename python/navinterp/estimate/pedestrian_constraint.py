"""The pedestrian motion constraint of the `smoother` method: a device carried by a walker (in the
hand, in front of the body) moves along the walker's direction of travel, so its velocity across
that direction and normal to the ground is small — a loose non-holonomic constraint.

Frames: body = the IMU's axes; navigation = the fixes' ENU frame. The walker's axes are rows
(forward, lateral, vertical) of unit vectors in the body frame: vertical the mean specific force's
direction over the walk, forward the first pass's mean body-frame direction of travel made
horizontal. They are constants of how the device is held; the rows go to the Rust core's
non-holonomic rows (`navinterp_core::filter::aiding::nonholonomic_rows`) with the pedestrian σ.

When (`pedestrian="auto"`): the accelerometer shows steps (`stillness.walking`), the IMU is not on
a foot (a foot's velocity swings from 0 to 4 m/s along and across its axes in every stride) and the
fixes do not show a vehicle's speeds; and the first pass shows the device held steadily relative to
the direction of travel: the body-frame direction of travel's mean resultant length at least
`STEADY_HOLD` (1 = always the same direction; a phone swinging in the hand or in a pocket that
turns relative to the walker scores lower and gets no constraint).

The walker's speed from the steps (`step_speed`): steps are peaks of the accelerometer norm
(`pedestrian.detect_steps`, at least `STEP_PEAK_M_S2` above the 2 s mean: a device held in the hand
in front feels softer steps than a foot or a pocket), the cadence per sample (steps per second, 0
standing); the step length is calibrated online from the GNSS while it is there: the median, over
the fixes of the last `CALIBRATION_S`, of the fixes' speed over the cadence — causal, as a real-time
filter could. The speed (step length × cadence) is applied along the walker's forward axis only
where the fixes have stopped (the last more than `FIX_GAP_S` ago), with σ a fraction of it.
"""

from __future__ import annotations

import numpy as np

from ..model import Fixes, Recording

# walking speed (m/s, the first pass's horizontal) above which the direction of travel is sampled
# for the walker's axes: below it (standing, turning on the spot) the direction is noise
WALKING_SPEED_M_S = 0.5
# mean resultant length of the body-frame direction of travel (horizontal part, 0–1) at least this
# for the device to count as steadily held: the rtklib hand-held walk scores 0.9, a uniformly
# turning device 0
STEADY_HOLD = 0.7


# the step band's RMS (m/s², `stillness.walking`) at least this: the rtklib hand-held walk, standing
# a fifth of the time, has 0.39 (walking()'s own 0.5 guards the rests of a still sensor, not this)
STEP_RMS_M_S2 = 0.3
# a step's peak of the accelerometer norm above its 2 s mean (m/s²): the rtklib walk's steps in the
# hand are 0.3–1 m/s² (at 0.8, pdr's default, half of them are missed)
STEP_PEAK_M_S2 = 0.3
# the step length from the fixes of the last this many seconds, once there are at least MIN_RATIOS
CALIBRATION_S = 60.0
MIN_RATIOS = 10
# the step speed is applied where the last fix is older than this (s): with the fixes there, they
# are better
FIX_GAP_S = 1.0
# the step speed's σ at the least (m/s): standing (cadence 0) is not exactly still
STEP_SPEED_FLOOR_M_S = 0.1


def carried_by_walker(recording: Recording, fixes: Fixes) -> bool:
    """Steps in the accelerometer, not a foot-mounted IMU, not a vehicle's speeds in the fixes."""
    from .navigation_filter import _vehicle_like
    from .stance import foot_mounted
    from .stillness import walking

    return (walking(recording, step_rms_m_s2=STEP_RMS_M_S2) and not foot_mounted(recording)
            and not _vehicle_like(recording, fixes))


def step_speed(recording: Recording, fixes: Fixes, time_offset: float) -> tuple[np.ndarray, str]:
    """Per sample the walker's speed from the steps (m/s; NaN where none: no step length calibrated
    yet, or a fix less than FIX_GAP_S ago) and a note. Fix times are the fixes' clock: IMU time
    t + `time_offset` (s)."""
    from .pedestrian import StepOptions, detect_steps

    t = recording.t
    steps = detect_steps(recording, StepOptions(step_length="constant", min_peak_m_s2=STEP_PEAK_M_S2))
    cadence = steps.speed  # steps per second (a length of 1), 0 standing
    ok = np.isfinite(fixes.position[:, :2]).all(axis=1)
    ft, fp = fixes.t[ok] - time_offset, fixes.position[ok, :2]
    out = np.full(len(t), np.nan)
    if len(ft) < 2 or not len(steps.length):
        return out, "step speed: no steps or too few fixes"
    # the fixes' speed over about a second, at the midpoints, against the cadence there
    spacing = float(np.median(np.diff(ft)))
    lag = max(1, round(1.0 / max(spacing, 1e-3)))
    close = (ft[lag:] - ft[:-lag]) < 2.0 * lag * spacing + 1e-9
    mid = 0.5 * (ft[lag:] + ft[:-lag])
    speed = np.linalg.norm(fp[lag:] - fp[:-lag], axis=1) / (ft[lag:] - ft[:-lag])
    c = np.interp(mid, t, cadence)
    good = close & (c > 0.5) & (speed > 0.3)
    mid, ratio = mid[good], speed[good] / c[good]
    # the step length after each ratio: the median of those of the last CALIBRATION_S (causal);
    # a sample takes the latest, which in a gap of the fixes is the last before it
    first = np.searchsorted(mid, mid - CALIBRATION_S)
    k_at = np.array([np.median(ratio[a:j + 1]) if j + 1 - a >= MIN_RATIOS else np.nan
                     for j, a in enumerate(first)])
    j = np.searchsorted(mid, t, side="right") - 1
    held = np.where(j >= 0, k_at[np.clip(j, 0, None)] if len(k_at) else np.nan, np.nan)
    use = (fix_gap(t, fixes, time_offset) > FIX_GAP_S) & np.isfinite(held)
    out[use] = held[use] * cadence[use]
    k = held[np.isfinite(held)]
    note = (f"step speed from {len(steps.length)} steps (cadence {1 / np.median(np.diff(steps.t_peak)):.2f} "
            f"steps/s), step length calibrated online from the fixes (median {np.median(k):.2f} m), applied "
            f"where the fixes stop: {np.mean(use):.0%} of the samples") if k.size else "step speed: no step length"
    return out, note


def walker_axes(quaternion: np.ndarray, velocity: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Rows forward, lateral, vertical of the walker in the body frame from a first pass's attitude
    (w, x, y, z, body → ENU) and velocity (m/s, ENU) per sample and the accelerometer (m/s², body),
    with the steadiness of the hold (mean resultant length of the horizontal body-frame direction
    of travel); None when the pass shows too little walking (fewer than 100 samples above
    WALKING_SPEED_M_S) to tell."""
    from scipy.spatial.transform import Rotation

    moving = np.linalg.norm(velocity[:, :2], axis=1) > WALKING_SPEED_M_S
    if moving.sum() < 100 or not np.isfinite(velocity[moving]).all():
        return None
    up = accel.mean(axis=0)
    up = up / np.linalg.norm(up)
    vb = Rotation.from_quat(quaternion[moving], scalar_first=True).inv().apply(velocity[moving])
    vb -= np.outer(vb @ up, up)  # the direction of travel in the device's horizontal plane
    u = vb / np.maximum(np.linalg.norm(vb, axis=1, keepdims=True), 1e-9)
    mean = u.mean(axis=0)
    steadiness = float(np.linalg.norm(mean))
    if steadiness < 1e-6:
        return None
    fwd = mean / steadiness
    return np.array([fwd, np.cross(up, fwd), up]), steadiness


def fix_gap(t: np.ndarray, fixes: Fixes, time_offset: float) -> np.ndarray:
    """Per sample (IMU time, s) the time since the last fix with a horizontal position (s; ∞ before
    the first)."""
    ok = np.isfinite(fixes.position[:, :2]).all(axis=1)
    ft = fixes.t[ok] - time_offset
    last = np.searchsorted(ft, t, side="right") - 1
    return np.where(last >= 0, t - ft[np.clip(last, 0, None)], np.inf)
