"""The per-epoch pseudo-measurements (magnetometer heading, a rest's zero velocity) carry the same
information per second whatever the covariance epoch rate: their σ is stated for a time
(`magnetic_correlation_s`, `zero_velocity_time_s`) and each epoch's row scaled to it
(`epoch_row_scale`). Before, one row per epoch with a fixed σ: halving the epoch interval doubled
their weight (MEMS figure-eight, seed 3: 0.217 m at 0.1 s epochs, 0.145 m at 0.05 s)."""

from __future__ import annotations

import numpy as np
import pytest
from simulated import max_horizontal_error, mems

from navinterp.errors import NavinterpError
from navinterp.estimate.methods import interpolate
from navinterp.estimate.navigation_filter import epoch_row_scale


def _run(res, rec, fixes, **options):
    sol = interpolate(rec, fixes, "smoother", declination_deg=res.scenario.magnetometer.earth.declination_deg,
                      **options)
    error = max_horizontal_error(sol, res)
    sigma = float(np.nanmax(np.linalg.norm(sol.position_sigma[:, :2], axis=1)))
    return error, sigma


def test_epoch_row_scale():
    # white (a rest): σ of the mean over 0.05 s, rows every 0.1 s each carry that over 0.1 s
    assert epoch_row_scale(0.05, 0.1, white=True) == pytest.approx(np.sqrt(0.5))
    assert epoch_row_scale(0.05, 0.05, white=True) == pytest.approx(1.0)
    # correlated over 1 s: ten rows 0.1 s apart together carry one σ; rows 2 s apart each carry it
    assert epoch_row_scale(1.0, 0.1, white=False) == pytest.approx(np.sqrt(10.0))
    assert epoch_row_scale(1.0, 2.0, white=False) == pytest.approx(1.0)


def test_the_epoch_rate_no_longer_weighs_the_magnetometer_and_the_rests():
    """Same recording, epochs every 0.1 s and every 0.05 s, the rests' σ stated for 0.05 s
    (`zero_velocity_time_s`): the largest horizontal σ of the walk within 2 % (with one σ per row,
    main before this change: 0.664 against 0.616 m, 8 %) and the errors within 3 cm (before 0.217
    against 0.145 m)."""
    res, rec, fixes = mems("figure-eight", 3, 30.0)
    e10, s10 = _run(res, rec, fixes, zero_velocity_time_s=0.05)
    e05, s05 = _run(res, rec, fixes, zero_velocity_time_s=0.05, epoch_interval_s=0.05)
    assert abs(s10 / s05 - 1.0) < 0.02, (s10, s05)
    assert abs(e10 - e05) < 0.03, (e10, e05)


def test_the_magnetometer_stated_over_a_second_helps_at_the_default_epochs():
    """The defaults (heading σ 1.3° over 1 s: rows of 4.1° every 0.1 s, where they were 5°):
    0.184 m on this seed where main had 0.217 m; the σ of the walk closer to that of 0.05 s
    epochs (0.657 against 0.622 m; before 0.664)."""
    res, rec, fixes = mems("figure-eight", 3, 30.0)
    # the gyro misalignment's states (consumer auto since) add their own σ: 0.660 m with them
    e10, s10 = _run(res, rec, fixes, misalignment=False)
    assert e10 < 0.20, e10
    assert s10 < 0.66, s10


def test_the_stated_times_are_checked():
    _, rec, fixes = mems("figure-eight", 3, 30.0)
    with pytest.raises(NavinterpError, match="magnetic_correlation_s"):
        interpolate(rec, fixes, "smoother", magnetic_correlation_s=0.0)
    with pytest.raises(NavinterpError, match="zero_velocity_time_s"):
        interpolate(rec, fixes, "smoother", zero_velocity_time_s=float("nan"))

