"""What the attitude filter and the smoother share: the filter's gains and tolerances, and the
inputs as the Rust core takes them. Its own module so that `filter` (the forward filter) and
`smoother` (forward–backward) both import it and neither imports the other."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tilt import G, _rows3


@dataclass
class FilterOptions:
    """Gains and tolerances (SI). Time constants: tilt ≈ 1/kp_acc s, heading ≈ 1/kp_mag s, offset
    estimate ≈ kp/ki s. `acc_tolerance` (m/s²) sets how fast the tilt correction fades when |a|
    departs from `gravity`; `declination_deg` (° east of north) turns magnetic into true ENU
    heading; `bias_limit` (rad/s) bounds each offset component."""

    kp_acc: float = 0.1
    kp_mag: float = 0.1
    ki_acc: float = 0.002
    ki_mag: float = 0.002
    acc_tolerance: float = 2.0
    gravity: float = G
    declination_deg: float = 0.0
    bias_limit: float = 0.2
    min_horizontal: float = 0.05



def contiguous_inputs(t, gyro, accel, mag=None, mag_weight=None):
    """The filter's inputs as C-contiguous float64 arrays of the shapes the Rust core takes."""
    t = np.ascontiguousarray(t, dtype=np.float64)
    gyro = np.ascontiguousarray(_rows3(gyro, "gyroscope"))
    accel = np.ascontiguousarray(_rows3(accel, "accelerometer"))
    if mag is not None:
        mag = np.ascontiguousarray(_rows3(mag, "magnetometer"))
    if mag_weight is not None:
        mag_weight = np.ascontiguousarray(mag_weight, dtype=np.float64)
    return t, gyro, accel, mag, mag_weight
