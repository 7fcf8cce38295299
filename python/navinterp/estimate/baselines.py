"""Biologging yardsticks: what any calibrated method must beat.

- `StraightLine`: per axis, linear in time between consecutive fixes.
- `DeadReckoningLinear` (tagtools `fit_tracks`): a dead-reckoned track (speed × heading), corrected
  on every segment between consecutive fixes by its misfit at the segment's end, spread linearly in
  time.
- `RotateScale` (Gundog.Tracks): every dead-reckoned segment rotated and scaled (a similarity in
  the horizontal plane) so that it starts and ends on the fixes.

Frames and conventions: positions in the fixes' frame (ENU unless the fixes say otherwise), metres;
`heading` ψ (N,) rad is the ENU yaw of the direction of travel: angle from the frame's x axis
(east), counter-clockwise, unwrapped. Navigation-stage helpers shared with the heading methods
(`resolve_heading`, `dead_reckon`, `linear_z`) live here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Solution
from .fix_checks import TooFewFixesError, check_fixes
from .linear_model import AXES
from .segment_similarity import DETERMINED, SimilarityOptions, fit_knots, fit_segments

FORWARD_AXIS_ANGLE = {0: 0.0, 1: np.pi / 2}
BRIDGED_RUNS = ("fit", "chord")  # how a bridged speed's scale on runs of unmeasured segments is solved
HEADING_SOURCES = ("compass", "gyro")  # body axis of travel → its angle from body x in the body xy plane


@dataclass
class BaselineOptions:
    """Settings of the baselines (units in the names)."""

    assumed_speed_m_s: float | None = None  # StraightLine: the fastest plausible speed (m/s), bounds the excursion
    # off the chord; None: from the fixes' own chord speeds, at least a walker's (`speed_scale`)
    fix_sigma_m: float = 0.5  # std of a fix that gives none (m)
    speed_m_s: float | None = None  # dead reckoning: constant speed when no speed channel is given
    speed_channel: str = "speed"  # dead reckoning: channel of a measured speed (m/s), used if present; "depth-rate":
    # the speed from the depth rate over sin(pitch) (estimate/animal_speed.py)
    horizontal_speed: str = "auto"  # speed × cos(pitch): "on", "off", "auto" (on with a depth channel)
    forward_axis: int = 0  # body axis along which the board travels (0 = x, 1 = y; phone held flat: 1)
    declination_deg: float = 0.0  # ° east of true north, added to a magnetic heading computed from the recording
    tilt_window_s: float = 1.0  # moving-average window of the accelerometer for the compass tilt
    heading_source: str = "compass"  # without a given heading: "compass", or "gyro" (rotate-scale only)
    bridged_runs: str = "fit"  # a bridged speed on runs of segments with none measured: "fit" (one scale per run by
    # least squares with the fixes' σ, animal_speed.fit_bridged_runs) or "chord" (exact per segment)


# ---------------------------------------------------------------------------------------------- helpers
def moving_average(x: np.ndarray, t: np.ndarray, window_s: float) -> np.ndarray:
    """Centered moving average over `window_s` seconds (cumulative sums; per column)."""
    x = np.asarray(x, dtype=float)
    if window_s <= 0 or len(t) < 3:
        return x
    dt = float(np.median(np.diff(t)))
    half = max(0, round(window_s / dt / 2))
    if half == 0:
        return x
    c = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
    n = len(x)
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return (c[hi] - c[lo]) / (hi - lo).reshape((-1, *(1,) * (x.ndim - 1)))


def compass_heading(recording: Recording, forward_axis: int = 0, declination: float = 0.0,
                    tilt_window_s: float = 1.0) -> np.ndarray:
    """ENU yaw (rad, from east, counter-clockwise, unwrapped) of the body's travel axis from the
    tilt-compensated compass `navinterp.attitude.heading` (the accelerometer averaged over
    `tilt_window_s` so that walking accelerations do not tilt it). The magnetometer must be
    calibrated (hard iron removed)."""
    from ..attitude import heading as attitude_heading

    for ch in ("magnetometer", "accelerometer"):
        if ch not in recording:
            raise NavinterpError(f"no heading given and the recording has no {ch} channel to compute one "
                                 f"(channels: {sorted(recording.channels)})")
    acc = moving_average(recording["accelerometer"].data, recording.t, tilt_window_s)
    az = attitude_heading(recording["magnetometer"].data[:, :3], acc, declination)  # clockwise from north, body x
    return np.unwrap(np.pi / 2 - az + FORWARD_AXIS_ANGLE[forward_axis])


def heading_from_attitude(attitude: np.ndarray, forward_axis: int = 0) -> np.ndarray:
    """ENU yaw of the travel axis from quaternions (N, 4; w x y z, body → ENU): the azimuth of the
    body axis projected on the horizontal plane (tilt-compensated), unwrapped."""
    q = np.asarray(attitude, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise NavinterpError(f"attitude must have shape (N, 4) (w, x, y, z), got {q.shape}")
    q = q / np.linalg.norm(q, axis=1)[:, None]
    w, x, y, z = q.T
    if forward_axis == 0:  # first column of R
        ex, ey = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
    elif forward_axis == 1:  # second column of R
        ex, ey = 2 * (x * y - w * z), 1 - 2 * (x * x + z * z)
    else:
        raise NavinterpError(f"forward_axis must be 0 (x) or 1 (y), got {forward_axis}")
    if np.any(np.hypot(ex, ey) < 1e-6):
        raise NavinterpError("the travel axis is vertical at some samples: its heading is undefined")
    return np.unwrap(np.arctan2(ey, ex))


def gyro_heading(recording: Recording, forward_axis: int = 0) -> np.ndarray:
    """ENU yaw (rad, unwrapped) of the travel axis from the gyro-aided attitude *without* the
    magnetometer: tilt from the accelerometer, yaw the integrated gyro rate (zero at the start).
    A heading relative to the start, with the gyro's slow drift but none of the magnetometer's
    local disturbances (steel, electrics indoors); for methods that solve a rotation per segment
    between fixes (rotate-scale), where only the heading's changes within a segment matter."""
    from ..attitude import orient

    for ch in ("gyroscope", "accelerometer"):
        if ch not in recording:
            raise NavinterpError(f"a gyro heading needs a {ch} channel (channels: {sorted(recording.channels)})")
    return heading_from_attitude(orient(recording, use_magnetometer=False).q, forward_axis)


def resolve_heading(recording: Recording, heading: np.ndarray | None, forward_axis: int,
                    declination: float, tilt_window_s: float, method: str) -> tuple[np.ndarray, str]:
    """The heading per sample (given, or from the compass) and a note saying where it came from."""
    if heading is None:
        return (compass_heading(recording, forward_axis, declination, tilt_window_s),
                "heading from the tilt-compensated compass (navinterp.attitude.heading)")
    psi = np.asarray(heading, dtype=float)
    if psi.shape != (len(recording),):
        raise NavinterpError(f"{method}: heading must have shape ({len(recording)},), got {psi.shape}")
    if not np.all(np.isfinite(psi)):
        raise NavinterpError(f"{method}: heading is not finite at sample {int(np.flatnonzero(~np.isfinite(psi))[0])}")
    return unwrap(psi), "heading given by the caller"


def unwrap(psi: np.ndarray) -> np.ndarray:
    """`np.unwrap(psi)`, without its five temporaries when no step reaches π (a heading that is
    already continuous, the usual case for a given heading): then it is `psi` itself."""
    step = np.subtract(psi[1:], psi[:-1])
    np.abs(step, out=step)
    if step.size == 0 or step.max() < np.pi:
        return psi
    return np.unwrap(psi)


def resolve_speed(recording: Recording, speed: float | None, channel: str, method: str,
                  values: np.ndarray | None = None, forward_axis: int = 0,
                  horizontal_speed: str = "auto") -> tuple[np.ndarray, str]:
    """The speed and its note of `resolve_speed_bridged` (without the mask)."""
    u, note, _ = resolve_speed_bridged(recording, speed, channel, method, values, forward_axis, horizontal_speed)
    return u, note


def resolve_speed_bridged(recording: Recording, speed: float | None, channel: str, method: str,
                          values: np.ndarray | None = None, forward_axis: int = 0,
                          horizontal_speed: str = "auto") -> tuple[np.ndarray, str, np.ndarray]:
    """Speed per sample (m/s): `values` if given (a speed or, for rotate-scale, any speed proxy such
    as `step_activity`: its scale is solved per segment), else the named channel if present (its
    NaN spans filled, `animal_speed.speed_channel`; "depth-rate": the speed from the depth rate),
    else the constant (along the body's travel axis); then its horizontal part
    (`animal_speed.horizontal`: × cos(pitch) for a diving animal). The mask: the samples of a
    channel's long gaps bridged by its median (`animal_speed.fill_gaps`)."""
    from .animal_speed import DEPTH_RATE, horizontal, speed_channel

    bridged = np.zeros(len(recording), dtype=bool)
    if values is not None:
        u = np.asarray(values, dtype=float)
        if u.shape != (len(recording),) or not np.all(np.isfinite(u)):
            raise NavinterpError(f"{method}: speed must be a finite ({len(recording)},) array, got shape {u.shape}")
        notes = ["speed (or speed proxy) given by the caller"]
    elif channel in recording or channel == DEPTH_RATE:
        u, bridged, notes = speed_channel(recording, channel, method, forward_axis)
    elif speed is None:
        raise NavinterpError(f"{method}: the recording has no {channel!r} channel and no constant speed was given "
                             f"(options.speed_m_s, --speed)")
    else:
        if not (np.isfinite(speed) and speed > 0):
            raise NavinterpError(f"{method}: the constant speed must be a finite number > 0 m/s, got {speed!r}")
        u, notes = np.full(len(recording), float(speed)), [f"constant speed {speed:g} m/s"]
    u, hnote = horizontal(recording, u, forward_axis, horizontal_speed)
    return u, "; ".join(notes + ([hnote] if hnote else [])), bridged


def dead_reckon(t: np.ndarray, speed: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Horizontal dead-reckoned displacement (N, 2) from the first sample: Σ_{i<k} u_i·(cos ψ_i,
    sin ψ_i)·Δt_i (rectangle rule, cumulative sums)."""
    dt = np.diff(t)
    ds = speed[:-1] * dt
    out = np.empty((len(t), 2))
    out[0] = 0.0
    for a, f in enumerate((np.cos, np.sin)):
        step = f(psi[:-1])
        step *= ds
        np.cumsum(step, out=out[1:, a])
    return out


def fix_sigma(fixes: Fixes, default: float) -> np.ndarray:
    """Fix standard deviations (n, 3) with `default` where the fixes give none."""
    s = fixes.sigma.copy()
    s[~np.isfinite(s)] = default
    return s


def horizontal_fixes(fixes: Fixes, recording: Recording, needed: int, method: str, why: str) -> np.ndarray:
    """Indices of the fixes with both x and y, checked: inside the recording and at least `needed`
    distinct times with both coordinates (the error says how many and which times are there)."""
    flat = fixes.select(slice(None))
    flat.position = flat.position.copy()
    flat.position[:, 2] = np.nan
    check_fixes(flat, recording, 1, method, why)
    both = np.flatnonzero(np.isfinite(fixes.position[:, 0]) & np.isfinite(fixes.position[:, 1]))
    times = np.unique(fixes.t[both])
    if len(times) < needed:
        have = ", ".join(f"{v:g} s" for v in times) or "none"
        only = [f"{fixes.t[k]:g} s ({AXES[a]} only)" for k in range(len(fixes)) for a in (0, 1)
                if np.isfinite(fixes.position[k, a]) and not np.isfinite(fixes.position[k, 1 - a])]
        raise TooFewFixesError(
            f"{method} needs fixes with both x and y at {needed} or more distinct times ({why}); it has "
            f"{len(times)} ({have}){'; fixes with one coordinate only: ' + ', '.join(only) if only else ''}: "
            f"add {needed - len(times)} more")
    if len(times) < len(both):
        raise NavinterpError(f"{method}: several fixes with x and y share a time; merge them first")
    return both


def linear_z(recording: Recording, fixes: Fixes, default_sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Height linear in time between the fixes that give one (constant outside them), with its σ;
    NaN when no fix has a height."""
    known = np.isfinite(fixes.position[:, 2])
    if not known.any():
        n = len(recording)
        return np.full(n, np.nan), np.full(n, np.nan)
    s = fix_sigma(fixes, default_sigma)
    return _interp_with_sigma(recording.t, fixes.t[known], fixes.position[known, 2], s[known, 2])


def _interp_with_sigma(t, ft, fv, fs):
    """Linear interpolation of fix values and of their independent errors (σ at sample t)."""
    v = np.interp(t, ft, fv)
    if len(ft) == 1:
        return v, np.full(len(t), fs[0])
    j = np.clip(np.searchsorted(ft, t, side="right") - 1, 0, len(ft) - 2)
    w = np.clip((t - ft[j]) / (ft[j + 1] - ft[j]), 0.0, 1.0)
    return v, np.sqrt(((1 - w) * fs[j]) ** 2 + (w * fs[j + 1]) ** 2)


def bridge_variance(t: np.ndarray, ft: np.ndarray, q: float) -> np.ndarray:
    """Variance of a random walk of intensity q (m²/s per axis) pinned at the fix times: q·(t−a)(b−t)/(b−a)
    between fixes a, b; q·(time to the nearest fix) before the first and after the last. `t` increasing
    (a recording's time), `ft` sorted."""
    out = np.empty(len(t))
    if len(ft) > 1000:  # many fixes: per sample
        j = np.searchsorted(ft, t, side="right") - 1
        before, after = j < 0, j >= len(ft) - 1
        out[before] = q * (ft[0] - t[before])
        out[after] = q * (t[after] - ft[-1])
        mid = ~(before | after)
        a, b = ft[j[mid]], ft[j[mid] + 1]
        out[mid] = q * (t[mid] - a) * (b - t[mid]) / (b - a)
        return np.maximum(out, 0.0)
    # t increasing: the samples of each gap are one slice, so no per-sample index arrays
    edge = np.searchsorted(t, ft, side="left")  # first sample at or after each fix
    np.multiply(ft[0] - t[:edge[0]], q, out=out[:edge[0]])
    for k in range(len(ft) - 1):
        a, b, sl = ft[k], ft[k + 1], slice(edge[k], edge[k + 1])
        if sl.start < sl.stop:
            v = np.subtract(t[sl], a, out=out[sl])
            v *= q
            v *= b - t[sl]
            v /= b - a
    np.multiply(t[edge[-1]:] - ft[-1], q, out=out[edge[-1]:])
    return np.maximum(out, 0.0, out=out)


def misfit_variance(t: np.ndarray, ft: np.ndarray, excess: np.ndarray) -> np.ndarray:
    """Variance (len(t), k) of a path error known only at the fix times `ft` (sorted), where its
    variance is `excess` (len(ft), k: a fit's misfit beyond the fixes' own σ), carried linearly
    between them: (1−u)²·e_a + u²·e_b between fixes a and b (independent errors at the two, u the
    fraction of the gap), the nearest fix's before the first and after the last."""
    ex = np.asarray(excess, dtype=float).reshape(len(ft), -1)
    if len(ft) == 1:
        return np.repeat(ex, len(t), axis=0)
    j = np.clip(np.searchsorted(ft, t, side="right") - 1, 0, len(ft) - 2)
    u = np.clip((t - ft[j]) / (ft[j + 1] - ft[j]), 0.0, 1.0)[:, None]
    return (1.0 - u) ** 2 * ex[j] + u**2 * ex[j + 1]


def _residuals(fixes: Fixes, t: np.ndarray, pos: np.ndarray) -> np.ndarray:
    r = np.full((len(fixes), 3), np.nan)
    for a in range(3):
        if np.all(np.isnan(pos[:, a])):
            continue
        r[:, a] = fixes.position[:, a] - np.interp(fixes.t, t, pos[:, a])
    return r


def _solution(name, recording, fixes, pos, sig, notes, metadata=None) -> Solution:
    return Solution(method=name, t=recording.t, position=pos, position_sigma=sig, fixes=fixes,
                    residuals=_residuals(fixes, recording.t, pos), frame_name=fixes.frame_name, notes=notes,
                    metadata=metadata or {})


# StraightLine's excursion bound. The top speed assumed where the fixes cannot show a faster one: a
# brisk walker's (m/s)
WALKER_TOP_SPEED_M_S = 1.4
# the quantile of the fixes' chord speeds taken as the top speed: a chord is never longer than the path
# it spans, so its speed is at most the mover's; a high quantile rather than the largest, so that one
# bad fix does not set it
SPEED_QUANTILE = 0.9
# chords span at least this long over the fixes' noise: √2·σ_fix / (NOISE_SHARE · walker's speed),
# so that the noise adds at most a tenth of a walker's speed to a chord's (1 Hz GNSS of 2.5 m: 25 s)
NOISE_SHARE = 0.1
# the acceleration no mover navinterp tracks sustains (m/s², 1 g): between fixes a, b the path strays
# at most A·(t−a)(b−t)/2 off the chord, tighter than the speed's bound over gaps shorter than 4V/A
TOP_ACCELERATION_M_S2 = 9.81


def speed_scale(ft: np.ndarray, fp: np.ndarray, fs: np.ndarray, floor_m_s: float = WALKER_TOP_SPEED_M_S) -> float:
    """The top speed (m/s) along one axis that the fixes (times `ft` s sorted, positions `fp` m,
    σ `fs` m) show: the SPEED_QUANTILE of their chord speeds |p_j − p_k| / (t_j − t_k), each chord
    from a fix to the first one at least the noise span later (NOISE_SHARE), and never below
    `floor_m_s`: chords are lower bounds of the speed, so they can raise the assumption (a car's
    GNSS) but not lower it (a walk with turns, a loop's start and end fix show little)."""
    if len(ft) < 2:
        return float(floor_m_s)
    span = np.sqrt(2.0) * float(np.median(fs)) / (NOISE_SHARE * floor_m_s)
    j = np.searchsorted(ft, ft + span, side="left")
    k = np.flatnonzero(j < len(ft))
    j = j[k]
    dt = ft[j] - ft[k]
    ok = dt > 0
    if not ok.any():
        return float(floor_m_s)
    v = np.abs(fp[j[ok]] - fp[k[ok]]) / dt[ok]
    return max(float(floor_m_s), float(np.quantile(v, SPEED_QUANTILE)))


def _gap_length(t: np.ndarray, ft: np.ndarray) -> np.ndarray:
    """The length (s) of the gap between fixes that each time lies in (0 outside the fixes)."""
    if len(ft) < 2:
        return np.zeros(len(t))
    j = np.clip(np.searchsorted(ft, t, side="right") - 1, 0, len(ft) - 2)
    return np.where((t >= ft[0]) & (t <= ft[-1]), ft[j + 1] - ft[j], 0.0)


# ---------------------------------------------------------------------------------------------- methods
class StraightLine:
    """Straight-line interpolation between fixes, per axis, linear in time; constant before the
    first and after the last fix.

    Unknowns: none. Minimum: one fix on every axis to be estimated (axes no fix gives are NaN);
    two distinct times for anything but a constant.
    σ per axis: the fixes' σ interpolated, plus the largest excursion off the chord that a mover
    at top speed V and acceleration A could make, e(t) = (t−a)(b−t)/(b−a) · min(2V, A·(b−a)/2)
    between fixes a, b (it vanishes at the fixes and is V·(b−a)/2 midway on long gaps) and
    V·|t − nearest fix| outside them, taken as 2σ. V per axis: `assumed_speed_m_s` if given, else
    what the fixes' chord speeds show and at least a walker's (`speed_scale`); A: 1 g.
    """

    name = "straight-line"

    def __init__(self, options: BaselineOptions | None = None):
        self.options = options or BaselineOptions()

    def fit(self, recording: Recording, fixes: Fixes, heading: np.ndarray | None = None) -> Solution:
        """`heading` is accepted for a uniform interface and not used."""
        axes = check_fixes(fixes, recording, 1, self.name, "a position on that axis")
        o = self.options
        t = recording.t
        s = fix_sigma(fixes, o.fix_sigma_m)
        pos = np.full((len(t), 3), np.nan)
        sig = np.full((len(t), 3), np.nan)
        A = TOP_ACCELERATION_M_S2
        speeds = {}
        for a in axes:
            known = np.isfinite(fixes.position[:, a])
            ft = fixes.t[known]
            V = o.assumed_speed_m_s if o.assumed_speed_m_s is not None else speed_scale(
                ft, fixes.position[known, a], s[known, a])
            speeds[AXES[a]] = float(V)
            pos[:, a], sf = _interp_with_sigma(t, ft, fixes.position[known, a], s[known, a])
            inside = (t >= ft[0]) & (t <= ft[-1])
            # (t−a)(b−t)/(b−a)·min(2V, A(b−a)/2) between fixes; V·|Δt| outside
            e = np.where(inside, np.minimum(2.0 * V, 0.5 * A * _gap_length(t, ft)), V) * bridge_variance(t, ft, 1.0)
            sig[:, a] = np.sqrt(sf**2 + (e / 2.0) ** 2)
        told = "assumed" if o.assumed_speed_m_s is not None else "from the fixes' chord speeds, at least a walker's"
        notes = [f"excursion bound (taken as 2σ) from a top speed of "
                 f"{', '.join(f'{k} {v:.3g}' for k, v in speeds.items())} m/s ({told}) and {A:g} m/s²"]
        missing = [AXES[a] for a in range(3) if a not in axes]
        if missing:
            notes.append(f"axes without any fix coordinate are not estimated (NaN): {', '.join(missing)}")
        return _solution(self.name, recording, fixes, pos, sig, notes,
                         {"top_speed_m_s": speeds, "top_acceleration_m_s2": A})


class _SegmentDR:
    """Shared part of the two dead-reckoning baselines: the track and the segments."""

    name = "dead-reckoning"
    relative_heading = False  # True where a rotation per segment absorbs the heading's offset

    def _segments(self, t, d, ft, F, D, seg):
        """The path's horizontal part and the misfit at the fixes, segment by segment (each subclass's
        correction)."""
        raise NotImplementedError

    def __init__(self, options: BaselineOptions | None = None):
        self.options = options or BaselineOptions()
        if self.options.heading_source not in HEADING_SOURCES:
            raise NavinterpError(f"heading_source must be one of {HEADING_SOURCES}, got "
                                 f"{self.options.heading_source!r}")
        if self.options.bridged_runs not in BRIDGED_RUNS:
            raise NavinterpError(f"bridged_runs must be one of {BRIDGED_RUNS}, got {self.options.bridged_runs!r}")

    def _track(self, recording, fixes, heading, speed):
        o = self.options
        idx = horizontal_fixes(fixes, recording, 2, self.name, "a segment between two fixes")
        source = o.heading_source
        if heading is None and source == "compass" and self.relative_heading and "magnetometer" not in recording:
            source = "gyro"  # no compass: the gyro's relative heading, which the segment rotations absorb
        if heading is None and source == "gyro":
            if not self.relative_heading:
                raise NavinterpError(f"{self.name} needs an absolute heading: heading_source='gyro' gives one "
                                     f"relative to the start (rotate-scale solves the rotation per segment)")
            psi = gyro_heading(recording, o.forward_axis)
            hnote = ("heading from the gyro (attitude without the magnetometer): relative to the start, its "
                     "offset absorbed by each segment's rotation")
        else:
            psi, hnote = resolve_heading(recording, heading, o.forward_axis, float(np.radians(o.declination_deg)),
                                         o.tilt_window_s, self.name)
        u, snote, bridged = resolve_speed_bridged(recording, o.speed_m_s, o.speed_channel, self.name, speed,
                                                  o.forward_axis, o.horizontal_speed)
        F = fixes.position[idx, :2]
        if bridged.any():  # a speed channel's long gaps: their speed solved from the fixes
            from .animal_speed import bridge_segments, fit_bridged_runs

            if o.bridged_runs == "fit":  # runs of segments with no measured speed: with the fixes' σ
                runs = fit_bridged_runs(recording.t, u, bridged, psi, fixes.t[idx], F,
                                        fix_sigma(fixes, o.fix_sigma_m)[idx, :2])
                u, bridged, F = runs.u, runs.bridged, runs.F
                snote += f"; {runs.note}" if runs.note else ""
            u, bnote = bridge_segments(recording.t, u, bridged, psi, fixes.t[idx], F)
            snote += f"; {bnote}" if bnote else ""
        d = dead_reckon(recording.t, u, psi)
        return idx, d, F, [hnote, snote]

    def fit(self, recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
            speed: np.ndarray | None = None) -> Solution:
        """`heading` (N,) rad and `speed` (N,) per sample instead of the compass and the options'
        speed."""
        from .depth import height

        idx, d, F, notes = self._track(recording, fixes, heading, speed)
        t = recording.t
        ft = fixes.t[idx]
        D = np.column_stack([np.interp(ft, t, d[:, 0]), np.interp(ft, t, d[:, 1])])
        seg = np.clip(np.searchsorted(ft, t, side="right") - 1, 0, len(ft) - 2)
        pos_h, misfit = self._segments(t, d, ft, F, D, seg)
        # the dead-reckoning error as a random walk pinned at the fixes, intensity from the misfits
        q = float(np.mean(np.sum(misfit**2, axis=1) / (2.0 * np.diff(ft))))
        s = fix_sigma(fixes, self.options.fix_sigma_m)
        pos = np.full((len(t), 3), np.nan)
        sig = np.full((len(t), 3), np.nan)
        pos[:, :2] = pos_h
        for a in (0, 1):
            _, sf = _interp_with_sigma(t, ft, F[:, a], s[idx, a])
            sig[:, a] = np.sqrt(sf**2 + bridge_variance(t, ft, q))
        pos[:, 2], sig[:, 2], znote = height(recording, fixes, self.options.fix_sigma_m)
        notes += [znote] if znote else []
        notes.append(f"dead-reckoning error as a random walk of {q:.3g} m²/s per axis (from the segment misfits)")
        return _solution(self.name, recording, fixes, pos, sig, notes,
                         {"segment_misfit_m": misfit.tolist(), "drift_m2_s": q})


class DeadReckoningLinear(_SegmentDR):
    """Dead reckoning (speed × heading) corrected on every segment between consecutive fixes by the
    misfit at its end, spread linearly in time (tagtools `fit_tracks`).

    Unknowns: none (speed and heading are taken as given; a heading offset or speed scale error
    shows as a misfit and is removed only piecewise). Minimum: two fixes with x and y. Before the
    first fix the track is dead-reckoned back from it, after the last one forward from it
    (uncorrected). z: linear between the fixes that give one, else NaN.
    """

    name = "fit-tracks"  # its --method name (tagtools fit_tracks: dead reckoning, misfit spread linearly)

    @staticmethod
    def _segments(t, d, ft, F, D, seg):
        misfit = (F[1:] - F[:-1]) - (D[1:] - D[:-1])
        w = np.clip((t - ft[seg]) / (ft[seg + 1] - ft[seg]), 0.0, 1.0)
        after = t > ft[-1]
        w[after] = 1.0
        pos = F[seg] + (d - D[seg]) + w[:, None] * misfit[seg]
        # after the last fix: forward from it
        pos[after] = F[-1] + (d[after] - D[-1])
        return pos, misfit


class RotateScale(_SegmentDR):
    """Every dead-reckoned segment between consecutive fixes rotated and scaled (a similarity about
    its start) so that it starts and ends on the fixes (Gundog.Tracks).

    Unknowns per segment: a rotation and a scale (two numbers, exactly determined by its two
    fixes). Minimum: two fixes with x and y. The rotation and the scale absorb a constant heading
    offset and speed scale on each segment, so the heading may be relative (`heading_source="gyro"`:
    the gyro's, free of magnetic disturbances) and the speed a proxy (`speed=step_activity(rec)`:
    pedestrian dead reckoning, where standing still costs no distance). Bounded
    (`navinterp.estimate.segment_similarity`): a segment whose geometry cannot determine its
    similarity (dead-reckoned displacement short against the path length — out and back — or a
    rotation or scale far from the other segments') takes the prior rotation and scale of its
    neighbours and of the walker's median scale; the others are pulled toward that prior; on every
    segment the remaining misfit is spread linearly in time. The choice per segment is in the notes
    and `metadata["segments"]`. Before the first fix and after the last the nearest segment's
    rotation and scale are applied. z: linear.
    """

    name = "gundog"  # its --method name (Gundog.Tracks: rotate and scale per segment)
    relative_heading = True

    def _segments(self, t, d, ft, F, D, seg):
        dD = D[1:] - D[:-1]
        dF = F[1:] - F[:-1]
        zD = dD[:, 0] + 1j * dD[:, 1]
        zF = dF[:, 0] + 1j * dF[:, 1]
        # path length along each segment: out-and-back segments leave their similarity undetermined
        step = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(d, axis=0).T))])
        length = np.interp(ft[1:], t, step) - np.interp(ft[:-1], t, step)
        self._fit = fit_segments(zD, zF, length, self._chord_sigma, self.similarity or SimilarityOptions())
        z = self._fit.z
        rel = (d[:, 0] - D[seg, 0]) + 1j * (d[:, 1] - D[seg, 1])
        if self.spread == "distance":  # along the dead-reckoned path: none of it while standing
            at = np.interp(ft, t, step)
            w = np.clip((step - at[seg]) / np.maximum(at[seg + 1] - at[seg], 1e-12), 0.0, 1.0)
        else:
            w = np.clip((t - ft[seg]) / (ft[seg + 1] - ft[seg]), 0.0, 1.0)
        lin = w * ((zF - z * zD)[seg])  # what the similarity leaves, spread linearly
        after, before = t > ft[-1], t < ft[0]
        rel[after] = (d[after, 0] - D[-1, 0]) + 1j * (d[after, 1] - D[-1, 1])
        lin[after] = 0.0
        start = F[seg, 0] + 1j * F[seg, 1]
        start[after] = F[-1, 0] + 1j * F[-1, 1]
        zs = z[seg]
        # outside the fixes nothing is spread: there the end segments' exact similarity, where determined
        for k, m in ((0, before), (-1, after)):
            if self._fit.choice[k] == DETERMINED:
                zs[m] = zF[k] / zD[k]
        p = start + zs * rel + lin
        left = zF - z * zD  # the misfit the similarity leaves: the dead reckoning's error once corrected
        self._knots = None
        if self.continuous:  # between the fixes the similarity interpolated between knots at them
            p[~(after | before)], left = self._continuous(t, d, ft, F, zD, zF, length, seg, w,
                                                          ~(after | before))
        return np.column_stack([p.real, p.imag]), np.column_stack([left.real, left.imag])

    def _continuous(self, t, d, ft, F, zD, zF, length, seg, w, inside):
        """The path between the fixes under the similarity continuous along it
        (`segment_similarity.fit_knots`), and the misfit it leaves per segment, spread as the
        piecewise one's."""
        dd = np.diff(d[:, 0]) + 1j * np.diff(d[:, 1])  # increment i: sample i to i + 1
        wi = 0.5 * (w[:-1] + w[1:])
        wi = np.where(seg[:-1] == seg[1:], wi, w[:-1])  # an increment across a fix: its start segment's
        cw = np.concatenate([[0.0], np.cumsum(wi * dd)])
        at = np.interp(ft, t, cw.real) + 1j * np.interp(ft, t, cw.imag)
        zB = at[1:] - at[:-1]
        knots = fit_knots(zD, zF, zB, length, self._chord_sigma, self._fit, self.similarity or SimilarityOptions())
        self._knots = knots
        zi = (1.0 - wi) * knots[seg[:-1]] + wi * knots[seg[:-1] + 1]
        cz = np.concatenate([[0.0], np.cumsum(zi * dd)])
        cz_f = np.interp(ft, t, cz.real) + 1j * np.interp(ft, t, cz.imag)
        left = zF - (knots[:-1] * (zD - zB) + knots[1:] * zB)
        Fz = F[:, 0] + 1j * F[:, 1]
        p = Fz[seg] + (cz - cz_f[seg]) + w * left[seg]
        return p[inside], left

    similarity: SimilarityOptions | None = None  # None: the defaults
    spread = "time"  # the remaining misfit spread linearly in "time" (fit_tracks) or "distance" travelled
    continuous = False  # True: the similarity continuous along the path, knots at the fixes (fit_knots)

    def fit(self, recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
            speed: np.ndarray | None = None) -> Solution:
        from .segment_similarity import describe

        idx = horizontal_fixes(fixes, recording, 2, self.name, "a segment between two fixes")
        s = fix_sigma(fixes, self.options.fix_sigma_m)[idx, :2]
        self._chord_sigma = np.sqrt(np.sum(s[1:] ** 2 + s[:-1] ** 2, axis=1) / 2.0)
        sol = super().fit(recording, fixes, heading, speed)
        f = self._fit
        sol.notes.append(describe(f, fixes.t[idx]))
        if self._knots is not None:
            sol.notes.append("between the fixes the rotation and scale change linearly along the path walked, "
                             "from a knot at each fix to the next (least squares over the segments, toward the "
                             "same prior)")
            sol.metadata["knots"] = [{"t_s": float(a), "scale": float(abs(z)), "rotation_rad": float(np.angle(z))}
                                     for a, z in zip(fixes.t[idx], self._knots, strict=True)]
        sol.metadata["segments"] = [{"t0_s": float(a), "t1_s": float(b), "choice": c, "why": y,
                                     "scale": float(abs(z)), "rotation_rad": float(np.angle(z))}
                                    for a, b, c, y, z in zip(fixes.t[idx][:-1], fixes.t[idx][1:], f.choice, f.why,
                                                             f.z, strict=True)]
        return sol
