"""Pedestrian dead reckoning (`pdr`): steps detected in the accelerometer, their lengths by
Weinberg's model, the heading of the gyro fused with the magnetometer where it is undisturbed,
and the bounded per-segment rotate-and-scale (`segment_similarity`) onto the fixes.

Step model. A step is a peak of the vertical specific force (the accelerometer rotated into ENU by
the gyro's attitude; its norm without a gyroscope; smoothed over `smooth_s`, its slow mean over 2 s
removed) at least `min_peak_m_s2` high and `min_step_s` after the previous one; the
samples between two peaks less than `max_step_s` apart are one step. Its length is Weinberg's
K·(a_max − a_min)^¼ over the step (Weinberg, "Using the ADXL202 in pedometer and personal
navigation applications", Analog Devices AN-602, 2002), or K (step_length="constant"). The speed
is a step's length over its duration, 0 while standing. The coefficient K is one per walker,
calibrated from the fixes: the median scale of the segments whose geometry determines it, which is
also the scale prior of every segment (`segment_similarity`). Weinberg's exponent ¼ was fitted
to a waist-worn pedometer; how a walker's step length grows with the bounce depends on the walker
and on where the phone is carried. So the exponent p of (a_max − a_min)^p is calibrated per walker
too (`weinberg_exponent=None`, the default; `calibrate_exponent`): from the grid `EXPONENTS`, the
one under which the segments' scales agree best (the chord-weighted standard deviation of their
log scale), ¼ unless another is clearly better (`EXPONENT_MARGIN`), and ¼ with fewer than
`MIN_EXPONENT_SEGMENTS` segments that determine a scale.

Heading (ENU yaw of the travel axis, `forward_axis`): "fused" — the gyro's heading (the attitude
filter without the magnetometer, `navinterp.attitude.orient`) corrected for its slow drift by the
magnetometer: the field's azimuth in the gyro's frame (that frame levelled by the specific force
averaged in it over 2 s), less magnetic north's, is the gyro heading's offset; it is averaged (as
a unit vector) over `heading_window_s` of the samples that `detect_magnetic_disturbance` leaves
undisturbed, so that the tilt's wobble with every step and the local disturbances indoors do not
reach the heading, only the gyro's drift is taken out — or "gyro": the gyro alone, relative to
the start. Either way a rotation per segment absorbs what offset is left
(a phone carried turned in the pocket).

σ: the fixes' and the segment misfits' random walk (`RotateScale`), the error of each segment's
similarity carried along the path (`similarity_sigma`), and what the step model leaves out
(`uncertainty.UNMODELLED`, added by `interpolate`; docs/walkers.md, "pdr's σ")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..attitude.tilt import to_rotation
from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Solution
from .baselines import BaselineOptions, RotateScale, heading_from_attitude, moving_average
from .segment_similarity import SimilarityOptions

STEP_LENGTHS = ("weinberg", "constant")
WEINBERG_EXPONENT = 0.25  # Weinberg's (AN-602), kept where the fixes cannot tell another
EXPONENTS = np.arange(0.0, 1.0 + 1e-9, 0.125)  # the exponents tried in the calibration
# another exponent replaces ¼ only where it lowers the spread of the segments' log scales by this
# fraction: with 4–8 segments a few per cent is the noise of the labels, not the gait
EXPONENT_MARGIN = 0.1
MIN_EXPONENT_SEGMENTS = 4  # segments that determine a scale (closure ≥ min_closure), at least
TILT_WINDOW_S = 2.0  # "fused": the gyro frame's tilt corrected by the specific force averaged over this
PDR_HEADINGS = ("fused", "gyro")
# the relative σ (scale fraction, rotation rad) of a segment's similarity when no segment of the walk
# determines one (a loop from a fix back to it): the step coefficient and the heading offset are then
# the fallback's (K = 1 m, no rotation), not the fixes'
UNDETERMINED_SIGMA = 0.5


# a walker's gait, beyond which pdr warns that its step model does not hold: the median step (m; a
# brisk walk's is 0.7–0.9 m, a run's up to about 1.5) and the cadence (steps/s; a slow walk's is
# about 1.4). The rtklib drive_0708 car: 4.31 m at 0.21 steps/s
GAIT_STEP_MAX_M = 1.5
GAIT_CADENCE_MIN_HZ = 0.5


@dataclass
class StepOptions:
    """The step detector and step length model (units in the names)."""

    step_length: str = "weinberg"  # "weinberg": K·(a_max − a_min)^p per step; "constant": K
    weinberg_exponent: float | None = None  # p; None: calibrated per walker from the fixes (¼ by default)
    min_peak_m_s2: float = 0.8  # a step's peak of the accelerometer norm above its 2 s mean
    min_step_s: float = 0.3  # steps at most 3.3 per second
    max_step_s: float = 1.5  # a longer gap between peaks is standing, not a step
    smooth_s: float = 0.2  # moving average of the accelerometer norm before the peaks are found (first null 5 Hz)
    pdr_heading: str = "fused"  # "fused" (gyro and magnetometer, disturbances gated) or "gyro"
    heading_window_s: float = 20.0  # "fused": the gyro's drift taken out over this window


@dataclass
class Steps:
    """Detected steps: peak times (s), and per step (between consecutive peaks) its start and end
    sample, its length in units of K (m / K) and the speed proxy per sample; `amplitude` the step's
    a_max − a_min (m/s²) and `exponent` the p of its length amplitude^p (NaN: constant)."""

    t_peak: np.ndarray
    start: np.ndarray
    end: np.ndarray
    length: np.ndarray
    speed: np.ndarray
    amplitude: np.ndarray | None = None
    exponent: float = WEINBERG_EXPONENT

    def with_exponent(self, t: np.ndarray, exponent: float) -> Steps:
        """The same steps with lengths amplitude^exponent (and their speed)."""
        if self.amplitude is None:
            raise NavinterpError("these steps have no amplitudes (step_length='constant')")
        length = self.amplitude**exponent
        return Steps(self.t_peak, self.start, self.end, length, _step_speed(t, self.start, self.end, length),
                     self.amplitude, exponent)


def _step_speed(t: np.ndarray, start: np.ndarray, end: np.ndarray, length: np.ndarray) -> np.ndarray:
    """A step's length over its duration on its samples, 0 elsewhere (units of K per second)."""
    speed = np.zeros(len(t))
    for i, j, s in zip(start, end, length, strict=True):
        speed[i:j] = s / (t[j] - t[i])
    return speed


def detect_steps(recording: Recording, options: StepOptions | None = None, attitude: np.ndarray | None = None) -> Steps:
    """Steps and their lengths (module docstring); `speed` is per sample, in units of K per second.
    With `attitude` (N, 4; body → ENU) the vertical specific force is used instead of the norm: a
    phone swinging in the hand adds a horizontal acceleration at half the cadence (the arm's swing,
    several m/s²) that would make strides, not steps, the norm's peaks."""
    from scipy.signal import find_peaks

    o = options or StepOptions()
    if o.step_length not in STEP_LENGTHS:
        raise NavinterpError(f"step_length must be one of {STEP_LENGTHS}, got {o.step_length!r}")
    if "accelerometer" not in recording:
        raise NavinterpError(f"pdr needs an accelerometer channel to detect steps (channels: "
                             f"{sorted(recording.channels)})")
    t = recording.t
    f = np.asarray(recording["accelerometer"].data[:, :3], dtype=float)
    if attitude is not None:
        from ..attitude.tilt import to_rotation

        a = to_rotation(attitude).apply(f)[:, 2]
    else:
        a = np.linalg.norm(f, axis=1)
    a = moving_average(a, t, o.smooth_s)
    a = a - moving_average(a, t, 2.0)
    dt = float(np.median(np.diff(t)))
    peaks, _ = find_peaks(a, height=o.min_peak_m_s2, distance=max(1, round(o.min_step_s / dt)))
    gap = np.diff(t[peaks])
    keep = gap <= o.max_step_s
    start, end = peaks[:-1][keep], peaks[1:][keep]
    if o.step_length == "weinberg":
        amplitude = np.array([a[i:j + 1].max() - a[i:j + 1].min() for i, j in zip(start, end, strict=True)])
        p = WEINBERG_EXPONENT if o.weinberg_exponent is None else float(o.weinberg_exponent)
        length = amplitude**p
    else:
        amplitude, p = None, float("nan")
        length = np.ones(len(start))
    return Steps(t[peaks], start, end, length, _step_speed(t, start, end, length), amplitude, p)


def calibrate_exponent(t: np.ndarray, steps: Steps, heading: np.ndarray, ft: np.ndarray, F: np.ndarray,
                       min_closure: float = 0.5) -> tuple[float, str]:
    """The exponent p of the step length amplitude^p under which the segments between the fixes
    (times `ft`, horizontal positions `F`) need the most similar scales: each exponent of
    `EXPONENTS` dead-reckons the steps along `heading`, every segment with |zD| ≥ `min_closure` ×
    its path gets its scale |zF| / |zD|, and the spread is the standard deviation of the log scales
    weighted by the chord |zF| (a long segment's scale is the least disturbed by a fix's error).
    ¼ unless another exponent lowers that spread by `EXPONENT_MARGIN`; ¼ with fewer than
    `MIN_EXPONENT_SEGMENTS` such segments. Returns p and a note."""
    from .baselines import dead_reckon

    j = np.searchsorted(t, ft)
    zF = (F[1:, 0] - F[:-1, 0]) + 1j * (F[1:, 1] - F[:-1, 1])
    spread = []
    for p in EXPONENTS:
        d = dead_reckon(t, steps.with_exponent(t, float(p)).speed, heading)
        walked = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(d, axis=0).T))])
        zD = (d[j[1:], 0] - d[j[:-1], 0]) + 1j * (d[j[1:], 1] - d[j[:-1], 1])
        length = walked[j[1:]] - walked[j[:-1]]
        ok = (np.abs(zD) >= min_closure * np.maximum(length, 1e-12)) & (np.abs(zD) > 0) & (np.abs(zF) > 0)
        if ok.sum() < MIN_EXPONENT_SEGMENTS:
            return WEINBERG_EXPONENT, (f"step length exponent ¼ (Weinberg's): {int(ok.sum())} segments determine a "
                                       f"scale, fewer than {MIN_EXPONENT_SEGMENTS} to calibrate it")
        ls = np.log(np.abs(zF[ok] / zD[ok]))
        w = np.abs(zF[ok])
        spread.append(float(np.sqrt(np.average((ls - np.average(ls, weights=w)) ** 2, weights=w))))
    s = np.array(spread)
    k0 = int(np.argmin(np.abs(EXPONENTS - WEINBERG_EXPONENT)))
    k = int(np.argmin(s))
    if s[k] > (1.0 - EXPONENT_MARGIN) * s[k0]:
        k = k0
    p = float(EXPONENTS[k])
    return p, (f"step length exponent {p:g} calibrated from the fixes (spread of the segments' log scale "
               f"{s[k]:.3f}, {s[k0]:.3f} with Weinberg's ¼)")


def fused_heading(recording: Recording, gyro_q: np.ndarray, forward_axis: int, declination_deg: float,
                  window_s: float):
    """ENU yaw of the travel axis (rad, unwrapped), the gyro's (`gyro_q`: the attitude without the
    magnetometer) with its drift taken out by the undisturbed magnetometer (module docstring); the
    disturbance mask; a note."""
    from ..attitude.disturbance import detect_magnetic_disturbance

    psi = heading_from_attitude(gyro_q, forward_axis)
    t = recording.t
    m = np.asarray(recording["magnetometer"].data[:, :3], dtype=float)
    dist = detect_magnetic_disturbance(t, m, gyro_q)
    # the field's azimuth in the gyro's frame, that frame's tilt corrected by the specific force
    # averaged in it over `TILT_WINDOW_S` (the walking accelerations cancel there, gravity does not;
    # the gyro's own tilt errs 3–8° on a walk, which the azimuth would take twofold at a 63° dip, and
    # the body-frame average of a phone swinging in a pocket errs more)
    rot = to_rotation(gyro_q)
    up = moving_average(rot.apply(np.asarray(recording["accelerometer"].data[:, :3], dtype=float)), t, TILT_WINDOW_S)
    up /= np.linalg.norm(up, axis=1)[:, None]
    axis = np.cross(up, [0.0, 0.0, 1.0])
    sin = np.linalg.norm(axis, axis=1)
    level = Rotation.from_rotvec(axis / np.maximum(sin, 1e-12)[:, None] * np.arctan2(sin, up[:, 2])[:, None])
    m_n = (level * rot).apply(m)
    north = np.pi / 2 - np.radians(declination_deg)  # magnetic north's azimuth in ENU (from east, ccw)
    offset = np.exp(1j * (np.arctan2(m_n[:, 1], m_n[:, 0]) - north))  # the gyro frame's heading offset
    good = ~dist.mask
    if not good.any():
        return psi, dist.mask, ("heading: the gyro alone (the magnetometer is disturbed throughout); relative to the "
                                "start, each segment's rotation absorbs it")
    w = good.astype(float)
    num = moving_average(offset.real * w, t, window_s) + 1j * moving_average(offset.imag * w, t, window_s)
    den = moving_average(w, t, window_s)
    ok = den > 0.05  # a twentieth of the window undisturbed, at least
    ang = np.unwrap(np.angle(num[ok]))
    delta = np.interp(t, t[ok], ang)  # across long disturbances: the offsets at their edges, linearly
    note = (f"heading: the gyro's, its drift taken out by the magnetometer over {window_s:g} s windows "
            f"(disturbed on {100 * dist.mask.mean():.1f} % of samples, left out there)")
    return psi - delta, dist.mask, note


def similarity_sigma(t: np.ndarray, pos: np.ndarray, walked: np.ndarray, ft: np.ndarray, F: np.ndarray,
                     chord_sigma: np.ndarray, determined: np.ndarray, any_determined: bool,
                     options: SimilarityOptions) -> np.ndarray:
    """σ (len(t),) m per horizontal axis of the path `pos` (N, 2) from the error of its segments'
    similarity (rotation and scale). A relative error δz/z = ε + iθ (ε of the step coefficient,
    θ of the heading offset) moves the path by (ε + iθ)·c, c its deviation from the straight chord
    between its two fixes at the fraction walked (the remaining misfit is spread along the distance
    `walked`, so the path ends on the fixes whatever z is); before the first fix and after the last,
    c is the path's displacement from that fix. Per segment σ(δz/z): the ridge posterior of a
    determined one, 1/√(1/σ_d² + 1/τ²) with σ_d = σ_chord / |chord| (the two fixes' noise; the
    dead reckoning's own error along the path is the unmodelled densities', `uncertainty.UNMODELLED`)
    and τ = `prior_sigma`; τ for a segment that takes the prior of the others; `UNDETERMINED_SIGMA`
    when none determines one."""
    at = np.interp(ft, t, walked)
    length = np.diff(at)
    chord = np.hypot(*np.diff(F, axis=0).T)
    data = chord_sigma / np.maximum(chord, 1e-9)
    tau = options.prior_sigma if any_determined else UNDETERMINED_SIGMA
    rel = np.where(determined, 1.0 / np.sqrt(1.0 / np.maximum(data, 1e-12) ** 2 + 1.0 / tau**2), tau)
    seg = np.clip(np.searchsorted(ft, t, side="right") - 1, 0, len(ft) - 2)
    w = np.clip((walked - at[seg]) / np.maximum(length[seg], 1e-12), 0.0, 1.0)
    line = F[seg] + w[:, None] * (F[seg + 1] - F[seg])
    before, after = t < ft[0], t > ft[-1]
    line[before], line[after] = F[0], F[-1]
    return rel[seg] * np.hypot(*(pos - line).T)


class PedestrianDeadReckoning(RotateScale):
    """Steps × heading, dead-reckoned and carried onto the fixes by the bounded per-segment
    rotate-and-scale. Unknowns: the step coefficient K (per walker, the median segment scale) and
    per segment a rotation and a scale near it (priors). Minimum: two fixes with x and y."""

    name = "pdr"
    # a walker's step coefficient varies with the gait from one segment to the next more than a speed
    # sensor's scale: a looser prior (30 %, 0.3 rad); the misfit spread along the distance walked
    # (none of it while the walker stands at a landmark)
    similarity = SimilarityOptions(prior_sigma=0.3)
    spread = "distance"
    # the heading's drift and the gait change smoothly: the similarity continuous along the path, with
    # a knot at each fix (segment_similarity.fit_knots), not one per segment jumping at every fix
    continuous = True

    def __init__(self, options: BaselineOptions | None = None, steps: StepOptions | None = None):
        self.steps = steps or StepOptions()
        if self.steps.pdr_heading not in PDR_HEADINGS:
            raise NavinterpError(f"pdr_heading must be one of {PDR_HEADINGS}, got {self.steps.pdr_heading!r}")
        super().__init__(options)

    def fit(self, recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
            speed: np.ndarray | None = None, attitude: np.ndarray | None = None) -> Solution:
        from ..attitude import orient

        notes = []
        mask = None
        gyro_q = None
        if "gyroscope" in recording and ((heading is None and attitude is None) or speed is None):
            gyro_q = orient(recording, use_magnetometer=False).q  # tilt for the steps; heading relative
        if heading is None and attitude is None:
            if gyro_q is None:
                raise NavinterpError(f"pdr needs a gyroscope channel for the heading, or a heading or attitude given "
                                     f"(channels: {sorted(recording.channels)})")
            if self.steps.pdr_heading == "fused" and "magnetometer" in recording:
                heading, mask, note = fused_heading(recording, gyro_q, self.options.forward_axis,
                                                    self.options.declination_deg, self.steps.heading_window_s)
                notes.append(note)
            else:
                attitude = gyro_q
                notes.append("heading: the gyro alone (relative to the start; each segment's rotation absorbs it)")
        if heading is None and attitude is not None:
            heading = heading_from_attitude(attitude, self.options.forward_axis)
        given = not notes  # the caller's heading or attitude
        steps = None
        if speed is None:
            steps = detect_steps(recording, self.steps, gyro_q if attitude is None else attitude)
            if not len(steps.length):
                raise NavinterpError("pdr found no steps in the accelerometer (peaks of its vertical specific force "
                                     f"≥ {self.steps.min_peak_m_s2:g} m/s² above the mean, {self.steps.min_step_s:g}–"
                                     f"{self.steps.max_step_s:g} s apart): not a walk, or lower min_peak_m_s2")
            if self.steps.step_length == "weinberg" and self.steps.weinberg_exponent is None and heading is not None:
                from .baselines import horizontal_fixes

                idx = horizontal_fixes(fixes, recording, 2, self.name, "a segment between two fixes")
                p, pnote = calibrate_exponent(recording.t, steps, heading, fixes.t[idx], fixes.position[idx, :2],
                                              (self.similarity or SimilarityOptions()).min_closure)
                steps = steps.with_exponent(recording.t, p)
                notes.append(pnote)
            speed = steps.speed
        sol = super().fit(recording, fixes, heading=heading, speed=speed)
        if not given:  # the heading note is ours (above), not the caller's
            sol.notes = [n for n in sol.notes if n != "heading given by the caller"]
        if steps is not None:
            sol.notes = [n.replace("speed (or speed proxy) given by the caller", "speed from the detected steps")
                         for n in sol.notes]
        sol.notes[:0] = notes
        if steps is not None:
            scale = float(np.median([s["scale"] for s in sol.metadata["segments"] if s["choice"] ==
                                     "rotated and scaled"] or [np.nan]))
            model = (f"K·(a_max − a_min)^{steps.exponent:g} (Weinberg's model)" if self.steps.step_length == "weinberg"
                     else "K")
            lengths = scale * steps.length
            cadence = 1 / np.median(np.diff(steps.t_peak)) if len(steps.t_peak) > 1 else np.nan
            median_step = float(np.median(lengths))
            sol.notes.append(f"{len(steps.length)} steps detected, length {model} with K = {scale:.3g} calibrated "
                             f"from the fixes: median step {median_step:.2f} m, cadence {cadence:.2f} steps/s")
            if median_step > GAIT_STEP_MAX_M or cadence < GAIT_CADENCE_MIN_HZ:
                sol.notes.append(f"warning: these steps are not a walker's (median step {median_step:.2f} m, "
                                 f"cadence {cadence:.2f} steps/s; a walk is ≤ {GAIT_STEP_MAX_M:g} m at ≥ "
                                 f"{GAIT_CADENCE_MIN_HZ:g} steps/s): steps are missed, or the recording is not "
                                 "of a walker (a vehicle's vibration); pdr's path and σ do not hold")
            sol.metadata["steps"] = {"t_peak_s": steps.t_peak.tolist(), "k": scale, "length_m": lengths.tolist(),
                                     "exponent": steps.exponent}
        if mask is not None:
            sol.metadata["magnetic_disturbance"] = mask
        # σ of the similarity per segment, carried along the path (the segment misfits' random walk,
        # in σ already, is about 0 where the similarity absorbs them: one or two segments); the
        # fraction of a segment walked along the path's horizontal length, as its misfit is spread
        step = np.hypot(*np.diff(sol.position[:, :2], axis=0).T)
        walked = np.concatenate([[0.0], np.cumsum(np.nan_to_num(step))])
        from .baselines import horizontal_fixes
        from .segment_similarity import DETERMINED

        idx = horizontal_fixes(fixes, recording, 2, self.name, "a segment between two fixes")
        determined = np.array([seg["choice"] == DETERMINED for seg in sol.metadata["segments"]])
        extra = similarity_sigma(sol.t, sol.position[:, :2], walked, fixes.t[idx], fixes.position[idx, :2],
                                 self._chord_sigma, determined, bool(determined.any()),
                                 self.similarity or SimilarityOptions())
        sol.position_sigma[:, :2] = np.sqrt(sol.position_sigma[:, :2] ** 2 + extra[:, None] ** 2)
        sol.metadata["similarity_sigma_m"] = float(np.median(extra))
        sol.notes.append(f"σ holds the segments' rotation and scale errors carried along the path (median "
                         f"{np.median(extra):.2g} m per axis)")
        return sol
