"""rtklibexplorer GNSS + IMU: csv + .tag time fit, stale re-reads, .pos fixes, malformed input."""

from __future__ import annotations

import struct

import numpy as np
import pytest

import navinterp
from navinterp import FormatError, MalformedLinesError
from navinterp.readers.rtklib import read_rtklib_pos

POS_HEADER = ("%  GPST            latitude(deg) longitude(deg) height(m) Q  ns  sdn(m) sde(m) sdu(m) sdne(m) "
              "sdeu(m) sdun(m) age(s) ratio vn(m/s) ve(m/s) vu(m/s) sdvn sdve sdvu sdvne sdveu sdvun")


def pos_line(time, lat=40.0, lon=-105.0, h=1600.0, q=1, sdn=0.01, sde=0.02, sdu=0.03, vn=0.1, ve=0.2):
    return (f"2025/08/28 {time} {lat:.7f} {lon:.7f} {h:.4f} {q} 20 {sdn} {sde} {sdu} 0 0 0 0 0 "
            f"{vn} {ve} 0.3 0.04 0.05 0.06 0 0 0")


def write_set(tmp_path, rows, tag_records=None, start=(1756402240, 0.5), pos_lines=None, tail=b""):
    """An imu csv (LF), its .tag (offsets counted with CRLF), and optionally a .pos."""
    text = "\n".join(rows) + "\n"
    csv = tmp_path / "imu_1.csv"
    csv.write_text(text)
    if tag_records is None:  # one read per line, 10 ms apart
        tag_records, off = [], 0
        for i, r in enumerate(rows):
            off += len(r) + 2
            tag_records.append((10 * i, off))
    head = b"TIMETAG RTKLIB test".ljust(64, b"\x00")
    data = head + struct.pack("<Id", *start) + b"".join(struct.pack("<II", *r) for r in tag_records) + tail
    (tmp_path / "imu_1.csv.tag").write_bytes(data)
    if pos_lines is not None:
        (tmp_path / "gnss_1.pos").write_text("\n".join([POS_HEADER, *pos_lines]) + "\n")
    return csv


def imu_rows(n, start=1000, step=10):
    return [f"0.000,0.000,1.000,{0.001 * i:.3f},0.000,0.000,{start + step * i}" for i in range(n)]


def test_walk_real_data(datasets):
    d = navinterp.read(datasets / "rtklib-gnss-imu/walk_0827/imu_1730.csv")
    rec, m = d.recording, d.recording.metadata
    assert navinterp.detect_format(datasets / "rtklib-gnss-imu/walk_0827/imu_1730.csv") == "rtklib-gnss-imu"
    # 20457 lines: first and last cut off; of the 20455 complete, 6958 repeat the previous row's six
    # values under a new counter (stale re-reads), leaving ~100 Hz of real samples
    assert m["n_lines"] == 20457
    assert [(b.line, b.truncated) for b in m["bad_lines"]] == [(1, "first"), (20457, "last")]
    assert m["n_repeated_value_lines"] == 6958 and m["repeated_value_lines"][:3] == [5, 8, 11]
    assert m["n_duplicate_lines"] == 0
    assert len(rec) == 20455 - 6958
    assert rec.duration == pytest.approx(134.25, abs=0.01)
    assert rec.rate_stats().rate_hz == pytest.approx(100.5, abs=0.2)
    # GPST of t=0 from the tag (17:30:40.961 start) plus the fit: 2025/08/28 17:30:40.978
    assert m["epoch_gpst"] == pytest.approx(1756402240.978, abs=0.002)
    assert m["epoch_gpst_text"] == "2025/08/28 17:30:40.978 GPST"
    fit = m["counter_fit"]
    assert fit["residual_rms_s"] < 0.003 and fit["residual_max_s"] < 0.006
    assert fit["clock_rate_ppm"] == pytest.approx(10.9, abs=0.5)
    # at rest at the start, the specific force is gravity (~1.01 g with this IMU's scale)
    g = np.linalg.norm(rec["accelerometer"].data[:100], axis=1).mean()
    assert g == pytest.approx(9.92, abs=0.05)
    assert rec["accelerometer"].raw[0] == pytest.approx([-0.017, -0.007, 1.011])
    assert rec["gyroscope"].data[0, 0] == pytest.approx(0.038 * np.pi / 180)
    # fixes: 536 solutions, first at the ENU origin 1.229 s before the IMU starts; 65 % fixed
    fx = d.fixes
    assert len(fx) == 536
    assert fx.t[0] == pytest.approx(-1.2288, abs=1e-3)
    np.testing.assert_allclose(fx.position[0], 0.0, atol=1e-9)
    assert (fx.metadata["n_fixed"], fx.metadata["n_float"]) == (349, 187)
    np.testing.assert_allclose(fx.sigma[0], [0.0098995, 0.0098995, 0.01])
    np.testing.assert_allclose(fx.velocity[0], [-0.002, 0.001, 0.027])  # ve, vn, vu
    assert fx.extra["Q"][0] == 1 and fx.extra["ns"][0] == 25
    assert any("5 of them outside" in n for n in d.notes)


def test_walk_keep_repeated_values(datasets):
    rec = navinterp.read(datasets / "rtklib-gnss-imu/walk_0827/imu_1730.csv", repeated_values="keep").recording
    assert len(rec) == 20455
    assert rec.rate_stats().median_dt_s == pytest.approx(0.006, abs=1e-5)  # the logger's ~166 Hz polling


def test_drive_real_data(datasets):
    d = navinterp.read(datasets / "rtklib-gnss-imu/drive_0708/imu_1934.csv")
    rec, m = d.recording, d.recording.metadata
    assert m["n_bad_lines"] == 0 and m["n_repeated_value_lines"] == 1138
    assert len(rec) == 54860 - 1138
    assert rec.rate_stats().median_dt_s == pytest.approx(0.010, abs=1e-5)
    assert rec.duration == pytest.approx(548.60, abs=0.01)  # 9.1 min
    assert m["epoch_gpst_text"] == "2025/07/08 19:34:21.990 GPST"
    assert m["counter_fit"]["residual_rms_s"] < 0.004
    fx = d.fixes
    assert len(fx) == 2197 and fx.metadata["n_fixed"] == 2189  # 99.6 % fixed
    np.testing.assert_allclose(fx.position[0], 0.0, atol=1e-9)
    assert np.linalg.norm(rec["accelerometer"].data[:100], axis=1).mean() == pytest.approx(9.93, abs=0.05)


def test_time_fit_on_hand_made_set(tmp_path):
    rows = imu_rows(20)
    csv = write_set(tmp_path, rows, start=(1756402240, 0.25))
    rec = navinterp.read(csv).recording
    np.testing.assert_allclose(rec.t, np.arange(20) * 0.010, atol=1e-9)
    assert rec.metadata["epoch_gpst"] == pytest.approx(1756402240.25, abs=1e-6)
    assert rec.metadata["counter_fit"]["residual_rms_s"] < 1e-9


def test_duplicates_and_stale_rereads(tmp_path):
    rows = imu_rows(8)
    rows.insert(3, rows[2])  # exact duplicate line: line 4
    rows[6] = rows[5].rsplit(",", 1)[0] + ",1045"  # same values as line 6 with a new counter: stale re-read
    csv = write_set(tmp_path, rows)
    d = navinterp.read(csv)
    m = d.recording.metadata
    assert m["duplicate_lines"] == [4] and m["repeated_value_lines"] == [7]
    assert len(d.recording) == 7
    assert any("1 exact duplicate lines dropped (lines 4)" in n for n in d.notes)


def test_malformed_imu_lines_strict_and_skip(tmp_path):
    rows = imu_rows(10)
    rows[2] = "0.0,0.0,1.0,0.0,0.0,1020"  # 6 fields
    rows[4] = "0.0,abc,1.0,0.0,0.0,0.0,1040"
    rows[5] = "0.0,0.0,nan,0.0,0.0,0.0,1050"
    rows[7] = "0.0,0.0,1.0,0.0,0.0,0.1,1030"  # counter goes back
    rows[8] = "0.0,0.0,1.0,0.0,0.5,0.1,1060"  # repeats the counter of line 7 with other values
    csv = write_set(tmp_path, rows)
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(csv)
    got = [(b.line, b.reason) for b in e.value.bad_lines]
    assert got == [
        (3, "6 fields, expected 7"),
        (5, 'field 2 "abc" is not a number'),
        (6, 'field 3 "nan" is not finite'),
        (8, "IMU counter 1030 is before 1060 at line 7"),
        (9, "IMU counter 1060 repeats line 7 with different values"),
    ]
    assert str(csv) in str(e.value)
    d = navinterp.read(csv, on_bad_line="skip")
    np.testing.assert_array_equal(d.recording.metadata["line_numbers"], [1, 2, 4, 7, 10])
    np.testing.assert_allclose(d.recording.t, [0.0, 0.01, 0.03, 0.06, 0.09], atol=1e-9)


def test_truncated_tag(tmp_path):
    rows = imu_rows(5)
    csv = write_set(tmp_path, rows, tail=b"\x01\x02\x03")
    with pytest.raises(FormatError, match=r"truncated time-tag file: 3 bytes after record 5 \(byte 116\)"):
        navinterp.read(csv)
    d = navinterp.read(csv, on_bad_line="skip")
    assert len(d.recording) == 5
    assert any("3 bytes after record 5" in n for n in d.notes)
    (tmp_path / "imu_1.csv.tag").write_bytes(b"TIMETAG RTKLIB".ljust(70, b"\x00"))
    with pytest.raises(FormatError, match="70 bytes, the header needs 76"):
        navinterp.read(csv)


def test_tag_beyond_csv_and_missing_tag(tmp_path):
    rows = imu_rows(5)
    csv = write_set(tmp_path, rows, tag_records=[(0, 40), (10, 9999)])
    with pytest.raises(FormatError, match="byte 9999, beyond the 210 bytes"):
        navinterp.read(csv)
    (tmp_path / "imu_1.csv.tag").unlink()
    with pytest.raises(FormatError, match=r"no time-tag file imu_1.csv.tag"):
        navinterp.read(csv, format="rtklib-gnss-imu")
    assert navinterp.readers.FORMATS["rtklib-gnss-imu"].sniff(csv) is False


def test_pos_fixes_share_the_recording_time_base(tmp_path):
    rows = imu_rows(300)  # 3 s from tag start 17:30:40.500 GPST
    pos = [pos_line("17:30:40.250"), pos_line("17:30:41.500", lat=40.00001, lon=-105.00001, h=1601.0)]
    csv = write_set(tmp_path, rows, start=(1756402240, 0.5), pos_lines=pos)
    d = navinterp.read(csv)
    fx = d.fixes
    np.testing.assert_allclose(fx.t, [-0.25, 1.0], atol=1e-6)
    np.testing.assert_allclose(fx.position[0], 0.0, atol=1e-9)
    assert fx.position[1, 0] == pytest.approx(-0.8538, abs=1e-3)  # 1e-5 deg of longitude at 40 N
    assert fx.position[1, 1] == pytest.approx(1.1103, abs=1e-3)
    assert fx.position[1, 2] == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(fx.sigma[0], [0.02, 0.01, 0.03])  # sde, sdn, sdu -> east, north, up
    np.testing.assert_allclose(fx.velocity[0], [0.2, 0.1, 0.3])
    np.testing.assert_allclose(fx.velocity_sigma[0], [0.05, 0.04, 0.06])


def test_pos_malformed_lines(tmp_path):
    p = tmp_path / "x.pos"
    lines = [POS_HEADER, pos_line("17:30:40.000"), pos_line("17:30:40.250").rsplit(" ", 2)[0],
             pos_line("17:30:40.500").replace("1600.0000", "nan"), pos_line("17:30:40.750"),
             pos_line("17:30:40.750"), pos_line("17:30:40.600"), pos_line("17:3x:41.000")]
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(MalformedLinesError) as e:
        read_rtklib_pos(p)
    assert [(b.line, b.reason) for b in e.value.bad_lines] == [
        (3, "22 fields, expected 24"),
        (4, 'field 5 "nan" is not finite'),
        (6, "time 2025/08/28 17:30:40.750 repeats the time of line 5"),
        (7, "time 2025/08/28 17:30:40.600 is before line 5"),
        (8, '"2025/08/28 17:3x:41.000" is not a GPST date and time'),
    ]
    fx = read_rtklib_pos(p, on_bad_line="skip")
    np.testing.assert_allclose(fx.t, [0.0, 0.75])
    np.testing.assert_array_equal(fx.metadata["line_numbers"], [2, 5])
