"""A simulated Solution with a known truth, for examples, documentation figures and tests.

`simulated(preset, seed)` runs a simulator preset (`navinterp.sim.presets`) and fits the free-moving
double integration (`DoubleIntegration("free-double")`) with the *true* attitude (so the example
shows the position stage alone) to fixes taken from the truth (σ 5 cm) every `fix_every_s` seconds
up to `last_fix_s` (default: 80 % of the recording; the rest is extrapolated), and returns the
solution with the recording and the truth as a Reference. The magnetic-disturbance mask flags
samples whose measured field strength differs from the recording's median by more than `disturbance_ut` µT.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..estimate import DoubleIntegration, Options, Solution
from ..model import Channel, LocalFrame, Recording, Reference

ZURICH = LocalFrame(47.3769, 8.5417, 408.0)  # an ENU origin for the geodetic exports of the example


@dataclass
class Example:
    solution: Solution
    recording: Recording
    reference: Reference  # the truth at every sample
    checkpoints: Reference  # truth at a few withheld times (not fixes)


def simulated(preset: str = "free-path", seed: int = 1, fix_every_s: float = 8.0, last_fix_s: float | None = None,
              origin: LocalFrame | None = ZURICH, disturbance_ut: float = 3.0,
              duration: float | None = None) -> Example:
    from ..sim import presets

    res = presets.run(presets.scenario(preset, duration=duration), seed=seed)
    t, tr = res.t, res.truth
    rec = Recording(t, {
        "accelerometer": Channel("accelerometer", res.accel, "m/s^2", ("x", "y", "z")),
        "gyroscope": Channel("gyroscope", res.gyro, "rad/s", ("x", "y", "z")),
        "magnetometer": Channel("magnetometer", res.mag, "uT", ("x", "y", "z")),
    }, {"source": f"simulator preset {preset}, seed {seed}"})
    truth = Reference(t, tr.p, tr.q, geodetic_origin=origin)
    last = t[-1] * 0.8 if last_fix_s is None else last_fix_s
    fix_times = np.arange(0.0, last + 1e-9, fix_every_s)
    idx = np.unique(np.searchsorted(t, fix_times))
    fixes = truth.as_fixes(idx, sigma=0.05)
    # fixes every few seconds already: no zero-velocity pseudo-fixes, so the example stays the plain model
    sol = DoubleIntegration("free-double", Options(zero_velocity=False)).fit(rec, fixes, attitude=tr.q)
    strength = np.linalg.norm(res.mag, axis=1)
    sol.metadata["magnetic_disturbance"] = np.abs(strength - np.median(strength)) > disturbance_ut
    between = np.unique(np.searchsorted(t, fix_times[:-1] + fix_every_s / 2))
    between = np.append(between, np.searchsorted(t, (last + t[-1]) / 2))
    checkpoints = Reference(t[between], tr.p[between], tr.q[between], geodetic_origin=origin)
    return Example(sol, rec, truth, checkpoints)
