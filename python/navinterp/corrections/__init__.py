"""Sensor corrections (thesis ch. 4): temperature transfer and drift, block averaging."""

from .smoothing import block_average
from .temperature import ad22103_celsius, compensate_temperature

__all__ = ["ad22103_celsius", "block_average", "compensate_temperature"]
