"""The data model refuses what would silently corrupt a path: bad time vectors, mismatched lengths."""

from __future__ import annotations

import numpy as np
import pytest

from navinterp import Channel, Fixes, LocalFrame, NavinterpError, Recording, Reference


def acc(n):
    return Channel("accelerometer", np.zeros((n, 3)), "m/s^2", ("x", "y", "z"))


def test_time_must_increase_strictly_and_the_error_names_the_sample():
    with pytest.raises(NavinterpError, match=r"sample 3 \(0\.2 s\) follows sample 2 \(0\.3 s\); 1 such steps"):
        Recording(np.array([0.0, 0.1, 0.3, 0.2, 0.4]), {"accelerometer": acc(5)})
    with pytest.raises(NavinterpError, match=r"sample 2 .* follows sample 1 .*2 such steps"):
        Recording(np.array([0.0, 0.1, 0.1, 0.1]), {"accelerometer": acc(4)})
    with pytest.raises(NavinterpError, match="not finite at sample 1"):
        Recording(np.array([0.0, np.nan, 0.2]), {"accelerometer": acc(3)})


def test_channel_lengths_and_shapes_are_checked():
    with pytest.raises(NavinterpError, match="'accelerometer' has 4 samples, time has 5"):
        Recording(np.arange(5.0), {"accelerometer": acc(4)})
    with pytest.raises(NavinterpError, match=r"data shape \(4, 2\) does not fit axes"):
        Channel("gyroscope", np.zeros((4, 2)), "rad/s", ("x", "y", "z"))


def test_rate_stats_and_between():
    t = np.arange(0, 10, 0.01)
    t[500:] += 0.005  # one late sample
    rec = Recording(t, {"accelerometer": acc(len(t))})
    st = rec.rate_stats()
    assert st.n_samples == 1000
    assert st.median_dt_s == pytest.approx(0.01)
    assert st.max_dt_s == pytest.approx(0.015)
    assert st.rate_hz == pytest.approx(999 / 9.995)
    part = rec.between(1.0, 2.0)
    assert part.t[0] == pytest.approx(1.0) and part.t[-1] == pytest.approx(2.0) and len(part) == 101


def test_fixes_planar_positions_get_unknown_height_and_sigma_is_checked():
    f = Fixes(t=[0.0, 16.0, 38.0], position=[[0, 0], [10, 0], [0, 0]])
    assert np.isnan(f.position[:, 2]).all()
    assert f.sigma.shape == (3, 3) and np.isnan(f.sigma).all()
    np.testing.assert_array_equal(f.outside(0.0, 20.0), [2])
    with pytest.raises(NavinterpError, match=r"fix 1 at t=16\.0 s has a standard deviation <= 0"):
        Fixes(t=[0.0, 16.0], position=np.zeros((2, 3)), sigma=[[1, 1, 1], [0, 1, 1]])
    with pytest.raises(NavinterpError, match="fix time is not strictly increasing"):
        Fixes(t=[0.0, 16.0, 16.0], position=np.zeros((3, 3)))


def test_local_frame_round_trip_and_scale():
    frame = LocalFrame(47.3769, 8.5417, 408.0)  # Zurich
    # 0.001 deg of latitude is about 111.2 m north
    enu = frame.to_enu(np.array([47.3779]), np.array([8.5417]), np.array([408.0]))
    assert enu[0, 1] == pytest.approx(111.2, abs=0.2)
    assert abs(enu[0, 0]) < 1e-6
    back = frame.to_geodetic(enu)
    np.testing.assert_allclose(back, [[47.3779, 8.5417, 408.0]], atol=1e-9)


def test_reference_subset_as_fixes():
    ref = Reference(t=np.arange(5.0), position=np.arange(15.0).reshape(5, 3))
    fx = ref.as_fixes([0, 4], sigma=0.1)
    np.testing.assert_array_equal(fx.t, [0.0, 4.0])
    np.testing.assert_array_equal(fx.position[1], [12, 13, 14])
    assert fx.sigma[0, 0] == 0.1
