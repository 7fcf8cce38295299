"""Attitude: tilt and TRIAD, the real-time filter (`realtime`, the default of `orient`), the
complementary filter (`filter`), the forward–backward smoother
(`smoother`), magnetic disturbances, heading, and `orient` (`orientation`), the stage that runs them
on a Recording."""

from .disturbance import MagneticDisturbance, detect_magnetic_disturbance
from .filter import AttitudeEstimate, attitude_filter
from .heading import heading, roll_pitch
from .known_heading import correct_heading, headings_between_fixes, offset_from_heading_changes, remove_offset
from .options import FilterOptions
from .orientation import orient
from .realtime import RealtimeOptions, realtime_attitude
from .tilt import attitude_errors, static_gyro_offset, tilt_quaternion, triad

__all__ = [
           "AttitudeEstimate",
           "FilterOptions",
           "MagneticDisturbance",
           "RealtimeOptions",
           "attitude_errors",
           "attitude_filter",
           "correct_heading",
           "detect_magnetic_disturbance",
           "heading",
           "headings_between_fixes",
           "offset_from_heading_changes",
           "orient",
           "realtime_attitude",
           "remove_offset",
           "roll_pitch",
           "static_gyro_offset",
           "tilt_quaternion",
           "triad",
]
