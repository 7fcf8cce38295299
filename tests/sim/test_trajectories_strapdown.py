"""Truth trajectories have exact derivatives, and integrating their error-free IMU reproduces them."""

from __future__ import annotations

import numpy as np
import pytest

from navinterp import _core
from navinterp.sim import presets
from navinterp.sim.trajectories import GRAVITY, Motion, walking


def _integrate(t, st):
    return _core.strapdown(t, st.w_b, st.f_b, st.q[0], st.v[0], st.p[0])


@pytest.mark.parametrize("build", [
    lambda: presets.thesis_walk_trajectory(60.0),  # walk with wobble and tilt drift, 60 s
    lambda: presets.circle_trajectory(duration=60.0),
])
def test_error_free_imu_integrates_to_truth_below_a_millimetre(build):
    traj = build()
    t = np.arange(6000) / 100.0  # 60 s at 100 Hz
    st = traj.state(t)
    _, v, p = _integrate(t, st)
    assert np.abs(p - st.p).max() < 1e-3
    assert np.abs(v - st.v).max() < 1e-4
    # and the path really moves and turns (a test of a standing board would prove nothing)
    assert np.ptp(st.p[:, :2], axis=0).max() > 9.0
    assert np.abs(st.w_b).max() > 0.3


def test_derivatives_are_exact_against_finite_differences():
    traj = presets.thesis_walk_trajectory()
    t = np.linspace(4.0, 17.0, 2001)  # walking, wobbling, and the turn at x = 10 m
    h = 1e-5
    st, sp, sm = traj.state(t), traj.state(t + h), traj.state(t - h)
    np.testing.assert_allclose((sp.p - sm.p) / (2 * h), st.v, atol=1e-7)
    np.testing.assert_allclose((sp.v - sm.v) / (2 * h), st.a, atol=1e-6)
    w_fd = (sm.rotation.inv() * sp.rotation).as_rotvec() / (2 * h)  # body-frame rate
    np.testing.assert_allclose(w_fd, st.w_b, atol=1e-7)


def test_thesis_walk_meets_its_fixes_and_a_level_board_at_rest_reads_plus_g():
    traj = presets.thesis_walk_trajectory()
    st = traj.state(np.array([0.0, 16.0, 38.0]))
    np.testing.assert_allclose(st.p, [[0, 0, 0], [10, 0, 0], [0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(st.v, 0.0, atol=1e-12)
    np.testing.assert_allclose(st.f_b[0], [0.0, 0.0, GRAVITY], atol=1e-12)  # level at t = 0
    # walking out east, then back west after the turn at x = 10 m (yaw π)
    mid = traj.state(np.array([9.0, 26.0]))
    assert mid.v[0, 0] > 0.5 and mid.v[1, 0] < -0.3
    assert abs(mid.euler[1, 0] - np.pi) < 0.05
    # step accelerations at the 2 Hz cadence dominate the vertical specific force while walking
    t = np.arange(5.0, 13.0, 0.01)
    fz = traj.state(t).f_b[:, 2]
    spec = np.abs(np.fft.rfft(fz - fz.mean()))
    assert np.fft.rfftfreq(t.size, 0.01)[spec.argmax()] == pytest.approx(2.0, abs=0.15)


def test_foot_mounted_stance_has_zero_velocity():
    traj = presets._foot_trajectory()
    t = np.arange(0, traj.duration, 0.005)
    st = traj.state(t)
    speed = np.linalg.norm(st.v, axis=1)
    still = speed == 0.0
    assert 0.5 < still.mean() < 0.8  # stance 60 % of the strides plus standing at start and end
    assert speed.max() > 2.0  # the swing is fast
    assert np.abs(st.w_b[still]).max() < 1e-9  # a foot in stance does not rotate


def test_car_pitches_with_the_road_grade():
    traj = presets._car_trajectory()
    st = traj.state(np.array([175.0 / 14.0 + 4.0]))  # ~mid-climb of the first hill (5.3 % grade)
    assert -st.euler[0, 1] == pytest.approx(np.arctan(8.0 / 150.0), abs=0.01)
    assert Motion().kind == "trolley" and walking().step_frequency == 2.0
