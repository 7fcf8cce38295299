"""Thesis ch. 4 corrections through the Python API: AD22103 transfer, temperature drift, smoothing."""

from __future__ import annotations

import numpy as np
import pytest

from navinterp import BoardDescription, Channel, NavinterpError, Recording
from navinterp.corrections import ad22103_celsius, block_average, compensate_temperature


def test_ad22103_thesis_example():
    board = BoardDescription.thesis()
    t = ad22103_celsius(np.array([2282.93, 2261.0136]), board.temperature, board.volts_per_count)
    np.testing.assert_allclose(t, [26.48, 25.88], atol=0.01)


def test_temperature_compensation_maps_table_4_2_cold_to_warm():
    board = BoardDescription.thesis()
    a_t = board.sensors["accelerometer"].temperature_coefficient
    g_t = board.sensors["gyroscope"].temperature_coefficient
    assert (a_t, g_t) == (1.6042417e-5, 2.6652104e-5)
    cold = np.array([[2147.5679, 2216.3144]])
    out = compensate_temperature(cold[:, :1], np.array([1463.0238]), a_t, 2261.0136)
    assert out[0, 0] == pytest.approx(2120.0754, abs=1e-3)
    out = compensate_temperature(cold[:, 1], np.array([1463.0238]), g_t, 2261.0136)
    assert out[0] == pytest.approx(2169.1776, abs=1e-3)
    # the input is not modified
    assert cold[0, 0] == 2147.5679


def test_block_average_keeps_time_consistent_and_the_tail():
    n = 1003
    t = 1.7e9 + np.arange(n) * 0.01  # epoch seconds: large offset, small steps
    ramp = np.column_stack([np.arange(n), 2 * np.arange(n), np.zeros(n)]).astype(float)
    sat = np.zeros((n, 3), bool)
    sat[5, 1] = True
    rec = Recording(t, {"accelerometer": Channel("accelerometer", ramp, "m/s^2", ("x", "y", "z"),
                                                 raw=ramp.astype(np.uint16), saturated=sat)})
    out = block_average(rec, 100)
    assert len(out) == 11  # 10 full blocks and a partial one of 3 samples
    np.testing.assert_allclose(out.t[:10] - 1.7e9, 0.495 + np.arange(10), atol=1e-6)
    assert out.t[-1] - 1.7e9 == pytest.approx(10.01, abs=1e-6)
    np.testing.assert_allclose(out["accelerometer"].data[:, 0], [*(49.5 + 100 * np.arange(10)), 1001.0])
    assert out["accelerometer"].saturated[0, 1] and out["accelerometer"].saturated.sum() == 1
    assert out.metadata["block_average"] == 100
    with pytest.raises(NavinterpError, match="positive integer"):
        block_average(rec, 0)
