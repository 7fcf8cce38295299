"""Indoor Location Competition 2.0 phone logs: channels on the accelerometer's stamps, waypoints,
counted unknown types, malformed lines with exact line numbers."""

from __future__ import annotations

import numpy as np
import pytest

import navinterp
from navinterp import MalformedLinesError

WALK_A = "ms-indoor-2.0/site1_F1_5dd9ef979191710006b57086.txt"
WALK_B = "ms-indoor-2.0/site1_F1_5dd9efa7c5b77e0006b17367.txt"
HEAD = ["#\tstartTime:1000000", "#\ttype:1\tname:Test Accelerometer\tvendor:ACME\tresolution:0.01"]


def write(tmp_path, body, name="path.txt"):
    p = tmp_path / name
    p.write_text("\n".join(HEAD + body) + "\n")
    return p


def sample(ms, a=(0.0, 0.0, 9.8), g=(0.0, 0.0, 0.1), m=(20.0, 0.0, -40.0)):
    return [f"{ms}\tTYPE_ACCELEROMETER\t{a[0]}\t{a[1]}\t{a[2]}\t3",
            f"{ms}\tTYPE_GYROSCOPE\t{g[0]}\t{g[1]}\t{g[2]}\t3",
            f"{ms}\tTYPE_MAGNETIC_FIELD\t{m[0]}\t{m[1]}\t{m[2]}\t3"]


def test_first_walk(datasets):
    d = navinterp.read(datasets / WALK_A)
    rec, m = d.recording, d.recording.metadata
    assert navinterp.detect_format(datasets / WALK_A) == "ms-indoor"
    assert len(rec) == 5755
    assert rec.duration == pytest.approx(114.298)
    assert rec.rate_stats().rate_hz == pytest.approx(50.34, abs=0.01)
    assert m["epoch_unix_s"] == pytest.approx(1574562662.058)
    assert set(m["time_alignment"].values()) == {"same stamps as the accelerometer"}
    assert m["sensors"][1]["name"] == "BMI160 Accelerometer"
    assert m["sensors"][2]["name"] == "AK09911 Magnetometer"
    assert m["header"]["Model"] == "PBCM10"
    assert m["other_types"]["TYPE_WIFI"] == 8622 and m["other_types"]["TYPE_BEACON"] == 1
    assert rec["accelerometer"].data[0] == pytest.approx([-1.6145935, -0.5860138, 10.276016])
    assert rec["magnetometer_uncalibrated"].data[0] == pytest.approx(
        [-21.505737, -88.80005, -332.47528, -56.295776, -90.86304, -301.50452])
    # calibrated = uncalibrated - bias, on 99.3 % of the stamps (the phone pairs the events a sample
    # apart now and then)
    unc = rec["magnetometer_uncalibrated"].data
    same = np.all(np.abs(rec["magnetometer"].data - (unc[:, :3] - unc[:, 3:])) < 1e-3, axis=1)
    assert same.mean() == pytest.approx(0.993, abs=0.003)
    # phone held flat: mean specific force ~ g
    assert np.linalg.norm(rec["accelerometer"].data, axis=1).mean() == pytest.approx(9.8, abs=0.3)
    fx = d.fixes
    assert len(fx) == 17
    assert fx.t[0] == pytest.approx(-0.121)  # the first waypoint precedes the first sensor sample
    assert fx.position[0, :2] == pytest.approx([197.70462, 82.66885])
    assert np.isnan(fx.position[:, 2]).all()
    assert "floor map" in fx.frame_name
    assert "17 waypoints; 1 outside the sensor time span (kept)" in d.notes


def test_second_walk(datasets):
    d = navinterp.read(datasets / WALK_B)
    assert len(d.recording) == 3000
    assert d.recording.duration == pytest.approx(59.569)
    assert len(d.fixes) == 13
    assert d.recording.metadata["other_types"]["TYPE_BEACON"] == 404


def test_mismatched_stamps_are_interpolated_onto_the_accelerometer(tmp_path):
    body = []
    for i in range(5):
        body.append(f"{1000 + 20 * i}\tTYPE_ACCELEROMETER\t0\t0\t{9.0 + i}\t3")
        body.append(f"{1010 + 20 * i}\tTYPE_GYROSCOPE\t{0.1 * i}\t0\t0\t3")
        body.append(f"{1000 + 20 * i}\tTYPE_MAGNETIC_FIELD\t{i}\t0\t0\t3")
    body.append("1030\tTYPE_WAYPOINT\t1.5\t2.5")
    body.append("1040\tTYPE_WIFI\tssid\tbssid\t-60\t2412\t1")
    d = navinterp.read(write(tmp_path, body))
    rec = d.recording
    np.testing.assert_allclose(rec.t, [0, 0.02, 0.04, 0.06, 0.08])
    # gyro stamped 10 ms after each acc sample: first acc sample is before the gyro's span
    np.testing.assert_allclose(rec["gyroscope"].data[:, 0], [np.nan, 0.05, 0.15, 0.25, 0.35])
    assert "interpolated" in rec.metadata["time_alignment"]["gyroscope"]
    assert rec.metadata["time_alignment"]["magnetometer"] == "same stamps as the accelerometer"
    assert rec.metadata["other_types"] == {"TYPE_WIFI": 1}
    assert d.fixes.t[0] == pytest.approx(0.03)


def test_malformed_lines_strict_and_skip(tmp_path):
    body = [*sample(1000), *sample(1020)]
    body += ["1040\tTYPE_ACCELEROMETER\t0.0\t0.0",  # line 9: too few values
             "1040\tTYPE_GYROSCOPE\t0.0\tabc\t0.0\t3",  # line 10
             "1040\tTYPE_MAGNETIC_FIELD\t0.0\tNaN\t0.0\t3",  # line 11
             "1010\tTYPE_ACCELEROMETER\t0.0\t0.0\t9.8\t3",  # line 12: goes back
             "1020\tTYPE_GYROSCOPE\t0.0\t0.0\t0.1\t3",  # line 13: repeats line 7's time
             "10x0\tTYPE_WAYPOINT\t1.0\t2.0",  # line 14
             "1050\tWIFI\t1\t2"]  # line 15
    p = write(tmp_path, body)
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p)
    assert [(b.line, b.reason) for b in e.value.bad_lines] == [
        (9, "4 fields, TYPE_ACCELEROMETER needs at least 5"),
        (10, 'field 4 "abc" is not a number'),
        (11, 'field 4 "NaN" is not finite'),
        (12, "TYPE_ACCELEROMETER time 1010 ms is before 1020 ms at line 6"),
        (13, "TYPE_GYROSCOPE time 1020 ms repeats 1020 ms at line 7"),
        (14, 'field 1 "10x0" is not a time in ms'),
        (15, 'field 2 "WIFI" is not a TYPE_ name'),
    ]
    d = navinterp.read(p, on_bad_line="skip")
    assert len(d.recording) == 2
    assert d.recording.metadata["n_bad_lines"] == 7
    assert d.notes[0] == "line 9: 4 fields, TYPE_ACCELEROMETER needs at least 5"
