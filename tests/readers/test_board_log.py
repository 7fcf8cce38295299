"""The thesis board-log reader: counts, time base, channels, malformed lines with exact line numbers."""

from __future__ import annotations

import numpy as np
import pytest

import navinterp
from navinterp import BoardDescription, MalformedLinesError, MissingTimeBaseError

SAMPLE = "933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9"


def write(tmp_path, lines, end="\r\n", name="walk.log"):
    p = tmp_path / name
    p.write_bytes((end.join(lines) + end).encode())
    return p


def test_listing_sample_is_decoded_to_si_channels(tmp_path):
    p = write(tmp_path, [SAMPLE] * 10)
    rec = navinterp.read(p, duration=1.0).recording
    board = BoardDescription.thesis()
    assert navinterp.detect_format(p) == "board-log"
    assert rec.metadata["format"] == "board-log"
    # raw counts kept in the file's column order mapped to body axes: acc x = col 3, y = col 2
    np.testing.assert_array_equal(rec["accelerometer"].raw[0], [0x7F9, 0x7F5, 0x840])
    np.testing.assert_array_equal(rec["gyroscope"].raw[0], [0x7FD, 0x886, 0x7FB])
    np.testing.assert_array_equal(rec["magnetometer"].raw[0], [0x58E, 0x5D9, 0x7CC])
    # temperature: AD22103 transfer of 0x933 = 2355 counts
    v = 2355 * 2.5 / 4096 - 0.613
    expected_t = (v - 0.25 * 2.597 / 3.3) / (0.028 * 2.597 / 3.3)
    assert rec["temperature"].data[0] == pytest.approx(expected_t, abs=1e-9)
    # accelerometer z: temperature compensated then (counts - zero) * scale
    acc = board.sensors["accelerometer"]
    gain = 1 + acc.temperature_coefficient * (2355 - board.temperature.calibration_counts)
    assert rec["accelerometer"].data[0, 2] == pytest.approx((0x840 * gain - 2048.0) * acc.scale_si_per_count)
    assert rec["gyroscope"].unit == "rad/s"
    # the thesis's time base: dt = duration / number of samples
    assert rec.t[1] - rec.t[0] == pytest.approx(0.1)


def test_no_time_base_is_a_clear_error(tmp_path):
    p = write(tmp_path, [SAMPLE] * 3)
    with pytest.raises(MissingTimeBaseError, match=r"--rate HZ.*--duration S"):
        navinterp.read(p)
    with pytest.raises(MissingTimeBaseError, match="not both"):
        navinterp.read(p, rate=10.0, duration=2.0)


def test_strict_mode_names_first_bad_lines(tmp_path):
    lines = [SAMPLE, SAMPLE, "933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC", SAMPLE,
             "933,7F5,XYZ,840,886,7FD,7FB,224,269,58E,7CC,5D9", "", SAMPLE,
             "933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,1000", SAMPLE]
    p = write(tmp_path, lines)
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p, rate=74.0)
    got = [(b.line, b.reason) for b in e.value.bad_lines]
    assert got == [
        (3, "11 fields, expected 12"),
        (5, 'field 3 "XYZ" is not hexadecimal'),
        (6, "empty line"),
        (8, 'field 12 "1000" is outside the ADC range 0..FFF (0..4095)'),
    ]
    assert str(p) in str(e.value)
    assert "line 3: 11 fields" in str(e.value)


def test_skip_mode_reports_count_and_line_numbers_and_keeps_time(tmp_path):
    lines = ["7CC,5D9", SAMPLE, SAMPLE, "933,7F5", SAMPLE, SAMPLE]
    p = tmp_path / "cut.log"
    # truncated first line, bad interior line 4, truncated last line without line end
    p.write_bytes(("\r\n".join(lines) + "\r\n" + "933,7F5,7F").encode())
    d = navinterp.read(p, rate=10.0, on_bad_line="skip")
    meta = d.recording.metadata
    assert meta["n_bad_lines"] == 3
    assert [(b.line, b.truncated) for b in meta["bad_lines"]] == [(1, "first"), (4, None), (7, "last")]
    np.testing.assert_array_equal(meta["line_numbers"], [2, 3, 5, 6])
    # the dropped interior line leaves a gap in time
    np.testing.assert_allclose(d.recording.t, [0.0, 0.1, 0.3, 0.4])


def test_truncated_edges_are_tolerated_in_strict_mode(tmp_path):
    p = tmp_path / "edges.log"
    p.write_bytes(("F,5D9\n" + (SAMPLE + "\n") * 4 + "933,7").encode())
    d = navinterp.read(p, rate=50.0)
    assert len(d.recording) == 4
    assert [str(b) for b in d.recording.metadata["bad_lines"]] == [
        "line 1: 2 fields, expected 12 (truncated first line, dropped)",
        "line 6: 2 fields, expected 12 (truncated last line, dropped)",
    ]


def test_saturated_values_are_flagged_per_channel(tmp_path):
    sat = "933,FFF,7F9,000,886,7FD,7FB,224,269,58E,7CC,5D9"
    p = write(tmp_path, [SAMPLE, sat, sat, SAMPLE])
    rec = navinterp.read(p, rate=74.0).recording
    acc = rec["accelerometer"].saturated
    # acc y is column 2 (FFF), acc z column 4 (000)
    np.testing.assert_array_equal(acc.sum(axis=0), [0, 2, 2])
    assert rec["gyroscope"].saturated.sum() == 0


def test_missing_file_is_named(tmp_path):
    with pytest.raises(navinterp.FormatError, match="no such file"):
        navinterp.read(tmp_path / "nope.log", rate=1.0)
