"""Temperature: AD22103 counts -> degC, and the thesis's linear drift compensation (Rust core)."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..board import TemperatureSensor


def ad22103_celsius(counts: np.ndarray, sensor: TemperatureSensor, volts_per_count: float) -> np.ndarray:
    """Temperature in degC from AD22103 ADC counts: V = counts * volts_per_count - ground offset,
    T = (V - 0.25 V * Vs/3.3) / (28 mV/degC * Vs/3.3). The thesis example: 2282.93 counts -> 26.48 degC."""
    c = np.ascontiguousarray(counts, dtype=np.float64).ravel()
    return _core.ad22103_celsius(c, volts_per_count, sensor.ground_offset_v, sensor.supply_v)


def compensate_temperature(
    values: np.ndarray, temperature: np.ndarray, coefficient: float, reference: float, in_place: bool = False
) -> np.ndarray:
    """a_corr = coefficient * (T - reference) * a + a (thesis eq. 4.9/4.20), for (N,) or (N, K) values.

    `temperature` and `reference` in the unit the coefficient was fitted in (the thesis: raw counts).
    With `in_place`, a C-contiguous float64 `values` is overwritten instead of copied.
    """
    fresh = not (in_place and isinstance(values, np.ndarray) and values.dtype == np.float64
                 and values.flags.c_contiguous and values.flags.writeable)
    v = np.array(values, dtype=np.float64, order="C") if fresh else values
    _core.compensate_linear(v.reshape(len(v), -1), np.ascontiguousarray(temperature, dtype=np.float64),
                            float(coefficient), float(reference))
    return v
