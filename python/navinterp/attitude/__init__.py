"""Attitude: tilt-compensated magnetic heading (more to come from the attitude stage)."""

from .heading import heading, roll_pitch

__all__ = ["heading", "roll_pitch"]
