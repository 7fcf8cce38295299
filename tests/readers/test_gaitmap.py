"""gaitmap example: one foot's IMU (deg/s -> rad/s), heel marker reference, strides."""

from __future__ import annotations

import math

import numpy as np
import pytest

import navinterp
from navinterp import MalformedLinesError


def test_left_foot(datasets):
    p = datasets / "gaitmap-example/imu_sample.csv"
    assert navinterp.detect_format(p) == "gaitmap-example"
    d = navinterp.read(p)
    rec, ref = d.recording, d.reference
    assert len(rec) == 7928 and rec.duration == pytest.approx(7927 / 204.8) and rec.duration == pytest.approx(38.7,
                                                                                                                abs=0.01)
    # first row of the file: left acc_x 0.8808..., left gyr_z -0.0622... deg/s
    assert rec["accelerometer"].data[0, 0] == 0.8808107066241624
    assert rec["gyroscope"].data[0, 2] == pytest.approx(-0.06226105420289057 * math.pi / 180, rel=1e-15)
    # standing still at the start: |acc| = g
    assert np.linalg.norm(rec["accelerometer"].data[:100], axis=1).mean() == pytest.approx(9.85, abs=0.01)
    # the heel marker, mm -> m, 100 Hz: 2 x 20 m walk
    assert ref.metadata["marker"] == "L_FCC" and len(ref) == 3870 and ref.t[1] == 0.01
    assert ref.position[0, 0] == pytest.approx(33.250777, abs=1e-6)
    assert np.ptp(ref.position[:, 0]) == pytest.approx(20.28, abs=0.01)
    track = np.linalg.norm(np.diff(ref.position[:, :2], axis=0), axis=1).sum()
    assert track == pytest.approx(41.66, abs=0.01)
    assert sorted(ref.metadata["markers"]) == ["L_FCC", "L_FM5", "L_TOE", "R_FCC", "R_FM5", "R_TOE"]
    borders = rec.metadata["stride_borders"]
    assert len(borders["start"]) == 28 and borders["start"][:3].tolist() == [364, 584, 802]
    assert len(rec.metadata["stride_events"]["ic"]) == 28


def test_right_foot_and_raw_axes(datasets):
    d = navinterp.read(datasets / "gaitmap-example/imu_sample.csv", sensor="right_sensor")
    assert d.reference.metadata["marker"] == "R_FCC"
    assert len(d.recording.metadata["stride_borders"]["start"]) == 30
    assert len(d.recording.metadata["stride_events"]["ic"]) == 29
    raw = navinterp.read(datasets / "gaitmap-example/imu_sample_not_rotated.csv", sensor="right_sensor").recording
    assert raw.metadata["axes"] == "raw sensor axes"
    # same samples, other axes: the norms agree, the components do not
    a, b = d.recording["accelerometer"].data, raw["accelerometer"].data
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1), rtol=1e-12)
    assert raw["accelerometer"].data[0, 0] == 9.513275480139699 and a[0, 2] == 9.513275480139699
    with pytest.raises(ValueError, match="sensor must be one of"):
        navinterp.read(datasets / "gaitmap-example/imu_sample.csv", sensor="hip")


def test_malformed_lines(tmp_path):
    head = "sensor,left_sensor,left_sensor,left_sensor,left_sensor,left_sensor,left_sensor\n" \
           "axis,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n"
    p = tmp_path / "imu_sample.csv"
    p.write_text(head + "0,0,0,9.8,0,0,0\n1,0,0,9.8,0,0\n2,0,x,9.8,0,0,0\n2,0,0,9.8,0,0,0\n4,0,0,9.8,0,0,180\n")
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p)
    assert [(b.line, b.field, b.reason) for b in e.value.bad_lines] == [
        (4, None, "6 fields, expected 7"), (5, "left_sensor.acc_y", '"x" is not a number')]
    rec = navinterp.read(p, on_bad_line="skip").recording
    np.testing.assert_array_equal(rec.t, np.array([0, 2, 4]) / 204.8)
    assert rec["gyroscope"].data[2, 2] == pytest.approx(math.pi)
    assert rec.metadata["n_bad_lines"] == 2
