"""Walking-step detection on real recordings: zero-velocity pseudo-fixes are only safe for walkers."""

from __future__ import annotations

import navinterp
from navinterp.estimate.stillness import walking


def test_walks_have_steps_and_the_car_has_none(datasets):
    phone = navinterp.read(datasets / "ms-indoor-2.0/site1_F1_5dd9ef979191710006b57086.txt").recording
    car = navinterp.read(datasets / "rtklib-gnss-imu/drive_0708/imu_1934.csv").recording
    # the car's suspension puts energy in the step band too (~0.3 m/s² RMS), but not steps' 1-6 m/s²
    assert walking(phone)
    assert not walking(car)
