"""Pedestrian dead reckoning (`pdr`): steps detected in the accelerometer, their lengths by
Weinberg's model, the heading of the gyro fused with the magnetometer where it is undisturbed,
and the bounded per-segment rotate-and-scale (`segment_similarity`) onto the fixes.

Step model. A step is a peak of the accelerometer norm (smoothed over `smooth_s`, its slow mean
over 2 s removed) at least `min_peak_m_s2` high and `min_step_s` after the previous one; the
samples between two peaks less than `max_step_s` apart are one step. Its length is Weinberg's
K·(a_max − a_min)^¼ over the step (Weinberg, "Using the ADXL202 in pedometer and personal
navigation applications", Analog Devices AN-602, 2002), or K (step_length="constant"). The speed
is a step's length over its duration, 0 while standing. The coefficient K is one per walker,
calibrated from the fixes: the median scale of the segments whose geometry determines it, which is
also the scale prior of every segment (`segment_similarity`).

Heading (ENU yaw of the travel axis, `forward_axis`): "fused" — the attitude filter's
(`navinterp.attitude.orient`: the gyro, with the magnetometer weighted to zero where
`detect_magnetic_disturbance` flags it), or "gyro" — the gyro alone, relative to the start. Either
way a rotation per segment absorbs what offset is left (a phone carried turned in the pocket)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..solution import Solution
from .baselines import BaselineOptions, RotateScale, heading_from_attitude, moving_average

STEP_LENGTHS = ("weinberg", "constant")
PDR_HEADINGS = ("fused", "gyro")


@dataclass
class StepOptions:
    """The step detector and step length model (units in the names)."""

    step_length: str = "weinberg"  # "weinberg": K·(a_max − a_min)^¼ per step; "constant": K
    min_peak_m_s2: float = 0.8  # a step's peak of the accelerometer norm above its 2 s mean
    min_step_s: float = 0.3  # steps at most 3.3 per second
    max_step_s: float = 1.5  # a longer gap between peaks is standing, not a step
    smooth_s: float = 0.1  # moving average of the accelerometer norm before the peaks are found
    pdr_heading: str = "fused"  # "fused" (gyro and magnetometer, disturbances gated) or "gyro"


@dataclass
class Steps:
    """Detected steps: peak times (s), and per step (between consecutive peaks) its start and end
    sample, its length in units of K (m / K) and the speed proxy per sample."""

    t_peak: np.ndarray
    start: np.ndarray
    end: np.ndarray
    length: np.ndarray
    speed: np.ndarray


def detect_steps(recording: Recording, options: StepOptions | None = None) -> Steps:
    """Steps and their lengths (module docstring); `speed` is per sample, in units of K per second."""
    from scipy.signal import find_peaks

    o = options or StepOptions()
    if o.step_length not in STEP_LENGTHS:
        raise NavinterpError(f"step_length must be one of {STEP_LENGTHS}, got {o.step_length!r}")
    if "accelerometer" not in recording:
        raise NavinterpError(f"pdr needs an accelerometer channel to detect steps (channels: "
                             f"{sorted(recording.channels)})")
    t = recording.t
    a = moving_average(np.linalg.norm(recording["accelerometer"].data[:, :3], axis=1), t, o.smooth_s)
    a = a - moving_average(a, t, 2.0)
    dt = float(np.median(np.diff(t)))
    peaks, _ = find_peaks(a, height=o.min_peak_m_s2, distance=max(1, round(o.min_step_s / dt)))
    gap = np.diff(t[peaks])
    keep = gap <= o.max_step_s
    start, end = peaks[:-1][keep], peaks[1:][keep]
    if o.step_length == "weinberg":
        length = np.array([(a[i:j + 1].max() - a[i:j + 1].min()) ** 0.25 for i, j in zip(start, end, strict=True)])
    else:
        length = np.ones(len(start))
    speed = np.zeros(len(t))
    for i, j, s in zip(start, end, length, strict=True):
        speed[i:j] = s / (t[j] - t[i])
    return Steps(t[peaks], start, end, length, speed)


class PedestrianDeadReckoning(RotateScale):
    """Steps × heading, dead-reckoned and carried onto the fixes by the bounded per-segment
    rotate-and-scale. Unknowns: the step coefficient K (per walker, the median segment scale) and
    per segment a rotation and a scale near it (priors). Minimum: two fixes with x and y."""

    name = "pdr"

    def __init__(self, options: BaselineOptions | None = None, steps: StepOptions | None = None):
        self.steps = steps or StepOptions()
        if self.steps.pdr_heading not in PDR_HEADINGS:
            raise NavinterpError(f"pdr_heading must be one of {PDR_HEADINGS}, got {self.steps.pdr_heading!r}")
        super().__init__(options)

    def fit(self, recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
            speed: np.ndarray | None = None, attitude: np.ndarray | None = None) -> Solution:
        from ..attitude import orient

        notes = []
        est = None
        if heading is None:
            if attitude is None:
                fused = self.steps.pdr_heading == "fused" and "magnetometer" in recording
                est = orient(recording, use_magnetometer=fused)
                attitude = est.q
                notes.append("heading: the gyro fused with the magnetometer, disturbed stretches gated out "
                             "(navinterp.attitude.orient)" if fused else
                             "heading: the gyro alone (relative to the start; each segment's rotation absorbs it)")
            heading = heading_from_attitude(attitude, self.options.forward_axis)
        steps = None
        if speed is None:
            steps = detect_steps(recording, self.steps)
            if not len(steps.length):
                raise NavinterpError("pdr found no steps in the accelerometer (peaks of its norm "
                                     f"≥ {self.steps.min_peak_m_s2:g} m/s² above the mean, {self.steps.min_step_s:g}–"
                                     f"{self.steps.max_step_s:g} s apart): not a walk, or lower min_peak_m_s2")
            speed = steps.speed
        sol = super().fit(recording, fixes, heading=heading, speed=speed)
        sol.notes[:0] = notes
        if steps is not None:
            scale = float(np.median([s["scale"] for s in sol.metadata["segments"] if s["choice"] ==
                                     "rotated and scaled"] or [np.nan]))
            model = ("K·(a_max − a_min)^¼ (Weinberg)" if self.steps.step_length == "weinberg" else "K")
            lengths = scale * steps.length
            sol.notes.append(f"{len(steps.length)} steps detected, length {model} with K = {scale:.3g} calibrated "
                             f"from the fixes: median step {np.median(lengths):.2f} m, cadence "
                             f"{1 / np.median(np.diff(steps.t_peak)):.2f} steps/s")
            sol.metadata["steps"] = {"t_peak_s": steps.t_peak.tolist(), "k": scale, "length_m": lengths.tolist()}
        if est is not None and est.disturbance is not None:
            sol.metadata["magnetic_disturbance"] = est.disturbance.mask
        return sol
