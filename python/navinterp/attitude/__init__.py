"""Attitude: tilt-compensated magnetic heading (more to come from the attitude stage)."""

from .disturbance import MagneticDisturbance, detect_magnetic_disturbance
from .filter import AttitudeEstimate, FilterOptions, attitude_filter, orient
from .heading import heading, roll_pitch
from .known_heading import correct_heading, headings_between_fixes, offset_from_heading_changes, remove_offset
from .tilt import attitude_errors, static_gyro_offset, tilt_quaternion, triad

__all__ = [
           "AttitudeEstimate",
           "FilterOptions",
           "MagneticDisturbance",
           "attitude_errors",
           "attitude_filter",
           "correct_heading",
           "detect_magnetic_disturbance",
           "heading",
           "headings_between_fixes",
           "offset_from_heading_changes",
           "orient",
           "remove_offset",
           "roll_pitch",
           "static_gyro_offset",
           "tilt_quaternion",
           "triad",
]
