"""Tilt-compensated heading recovers the simulated heading under roll and pitch; unwrapped series."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from navinterp.attitude import heading, roll_pitch
from navinterp.sim.magnetic import EarthField


def readings(yaw_enu, pitch, roll, decl_deg=3.0):
    rot = Rotation.from_euler("ZYX", np.column_stack([yaw_enu, pitch, roll]))  # body -> ENU
    field = EarthField(48.5, 63.5, decl_deg).enu()
    return rot.apply(field, inverse=True), rot.apply([0, 0, 9.80665], inverse=True)


def test_heading_under_tilt_and_declination():
    rng = np.random.default_rng(0)
    yaw = rng.uniform(-np.pi, np.pi, 500)
    pitch, roll = rng.uniform(-1.2, 1.2, 500), rng.uniform(-1.2, 1.2, 500)
    m, a = readings(yaw, pitch, roll)
    true_heading = np.pi / 2 - yaw  # azimuth of body x, clockwise from true north
    got = heading(m, a, declination=np.radians(3.0), unwrap=False)
    err = np.angle(np.exp(1j * (got - true_heading)))
    assert np.max(np.abs(err)) < 1e-9
    r, p = roll_pitch(a)
    np.testing.assert_allclose(r, roll, atol=1e-12)
    np.testing.assert_allclose(p, pitch, atol=1e-12)
    # without declination the magnetic heading is 3° less
    mag_only = heading(m, a, unwrap=False)
    assert np.allclose(np.angle(np.exp(1j * (got - mag_only))), np.radians(3.0))


def test_series_is_unwrapped_through_several_turns():
    yaw = np.linspace(0, -6 * np.pi, 3000)  # three full turns (clockwise heading grows)
    m, a = readings(yaw, 0.3 * np.sin(yaw), 0.2 * np.cos(yaw))
    h = heading(m, a, declination=np.radians(3.0))
    assert np.all(np.abs(np.diff(h)) < 0.05)
    assert h[-1] - h[0] == pytest.approx(6 * np.pi, abs=1e-6)
