"""Fur seal (TrackReconstruction): 16 rows per second, 1 Hz depth, raw channels, GPS fixes inside
the recording only, partial seconds and malformed lines with exact line numbers."""

from __future__ import annotations

import numpy as np
import pytest

import navinterp
from navinterp import FormatError, MalformedLinesError
from navinterp.readers.furseal import HEADER

GPS_HEAD = "DateTime,Latitude,Longitude"


def rows_for(second, n=16, start_k=0, depth_k=8):
    out = []
    for k in range(start_k, start_k + n):
        depth = "2.5" if k == depth_k else ""
        out.append(f"22-Jul-2009,01:18:{second:02d},{depth},{k}.0,-1.0,60.0,0.1,0.2,{9.0 + k / 16:.4f}")
    return out


def write(tmp_path, rows, gps=None):
    p = tmp_path / "rawdata.csv"
    p.write_text("\n".join([HEADER, *rows]) + "\n")
    if gps is not None:
        (tmp_path / "gpsdata02.csv").write_text("\n".join([GPS_HEAD, *gps]) + "\n")
    return p


def test_real_recording(datasets):
    p = datasets / "furseal-trackreconstruction/rawdata.csv"
    d = navinterp.read(p, format="furseal")
    rec, m = d.recording, d.recording.metadata
    assert navinterp.FORMATS["furseal"].sniff(p)
    # 8319 seconds: 8318 full ones and a last one cut after 12 rows
    assert len(rec) == 8318 * 16 + 12 == 133100
    assert rec.rate_stats().rate_hz == pytest.approx(16.0)
    assert rec.rate_stats().dt_std_s == pytest.approx(0.0, abs=1e-9)
    assert rec.duration == pytest.approx(8318 + 11 / 16)
    assert m["epoch_text"] == "2009-07-22 01:18:55 UTC"
    assert m["partial_seconds"] == [{"which": "last", "second": "2009-07-22 03:37:33 UTC", "rows": 12,
                                     "lines": (133090, 133101), "placed": "start of the second"}]
    # depth once a second, on row 8 of each second
    depth = rec["depth"].data
    assert m["n_depth_samples"] == 8319 == int(np.isfinite(depth).sum())
    assert depth[8] == 2.5 and np.isnan(depth[:8]).all()
    assert rec["magnetometer"].unit == "raw" and rec["magnetometer"].axes == ("x", "y", "z")
    # forward-left-up: the magnetometer's sway and heave negated (FRD), the accelerometer's surge and sway (BRU)
    assert rec["accelerometer"].data[0] == pytest.approx([0.428, 0.34, 9.095])
    assert rec["accelerometer"].raw[0] == pytest.approx([-0.428, -0.34, 9.095])
    assert rec["magnetometer"].data[0] == pytest.approx([14.72, 16.12, -63.6])
    assert m["file_axes"] == {"magnetometer": "FRD", "accelerometer": "BRU"}
    # fixes: 276 in the file, 6 inside the recording (01:23:39 ... 03:37:25)
    fx = d.fixes
    assert len(fx) == 6
    assert (m["n_gps_fixes"], m["n_gps_before"], m["n_gps_after"]) == (276, 1, 269)
    t0 = 1 * 3600 + 18 * 60 + 55
    np.testing.assert_allclose(fx.t, np.array([5019, 6309, 7633, 9406, 10591, 13045]) - t0)
    np.testing.assert_allclose(fx.position[0, :2], 0.0, atol=1e-9)
    assert np.isnan(fx.position[:, 2]).all()
    assert fx.geodetic_origin.lat0 == pytest.approx(53.933058)
    # second fix 0.01028 deg north, 0.009055 deg west of the first: ~1144 m N, ~595 m W
    assert fx.position[1, :2] == pytest.approx([-594.6, 1144.2], abs=0.5)
    assert ("gpsdata02.csv: 276 fixes, 6 inside the recording; 1 before and 269 after it not returned as "
            "fixes") in d.notes


def test_partial_first_second_is_placed_at_its_end(tmp_path):
    rows = rows_for(55, n=4, start_k=12, depth_k=99) + rows_for(56) + rows_for(57, n=3)
    d = navinterp.read(write(tmp_path, rows), format="furseal", gps=False)
    t = d.recording.t
    np.testing.assert_allclose(t[:5], [0.0, 0.0625, 0.125, 0.1875, 0.25])
    assert d.recording.metadata["epoch_unix_s"] % 60 == pytest.approx(55.75)
    np.testing.assert_allclose(t[-3:], [1.25, 1.3125, 1.375])
    assert [p["which"] for p in d.recording.metadata["partial_seconds"]] == ["first", "last"]
    assert d.notes[0] == ("partial first second 2009-07-22 01:18:55 UTC: 4 rows (lines 2-5), placed at the end "
                          "of the second")


def test_malformed_lines_strict_and_skip(tmp_path):
    rows = rows_for(55) + rows_for(56) + rows_for(57) + rows_for(58)
    rows[3] = rows[3].rsplit(",", 1)[0]  # line 5: 8 fields
    rows[5] = rows[5].replace(",-1.0,", ",abc,")  # line 7
    rows[20] = rows[20].replace(",0.2,", ",NaN,")  # line 22
    rows[40] = rows[40].replace("01:18:57", "01:18:54")  # line 42: back in time
    p = write(tmp_path, rows)
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p, format="furseal", gps=False)
    got = [(b.line, b.reason) for b in e.value.bad_lines]
    assert [g for g in got if not g[1].startswith("second ")] == [
        (5, "8 fields, expected 9"),
        (7, 'field 5 "abc" is not a number'),
        (22, 'field 8 "NaN" is not finite'),
        (42, "time 01:18:54 is before 01:18:57 at line 41"),
    ]
    # the interior seconds that lost rows are incomplete: every one of their rows is listed
    assert (18, "second 01:18:56 has 15 rows, fewer than 16 (lines 18-33)") in got
    assert sum("01:18:57 has 15 rows" in r for _, r in got) == 15
    assert not any("01:18:55" in r for _, r in got)  # a short first second is a partial one, not an error
    d = navinterp.read(p, format="furseal", gps=False, on_bad_line="skip")
    # left: the first second's 14 rows (placed at its end) and the complete second 01:18:58
    np.testing.assert_array_equal(d.recording.metadata["line_numbers"], [2, 3, 4, 6, *range(8, 18), *range(50, 66)])
    assert d.recording.metadata["partial_seconds"][0]["rows"] == 14
    np.testing.assert_allclose(d.recording.t[:2], [0.0, 0.0625])
    assert d.recording.t[14] == pytest.approx(3 - 2 / 16)  # 01:18:58.000 minus the 01:18:55.125 start


def test_gps_fixes_inside_only_and_malformed_gps(tmp_path):
    rows = rows_for(55) + rows_for(56) + rows_for(57)
    gps = ["22-Jul-2009 01:18:50,53.9,-168.0", "22-Jul-2009 01:18:56,53.9,-168.0",
           "22-Jul-2009 01:18:57,53.9001,-168.0", "22-Jul-2009 01:19:30,53.95,-168.1"]
    p = write(tmp_path, rows, gps)
    d = navinterp.read(p, format="furseal")
    np.testing.assert_allclose(d.fixes.t, [1.0, 2.0])
    assert d.fixes.position[1, 1] == pytest.approx(11.13, abs=0.02)  # 1e-4 deg of latitude
    np.testing.assert_array_equal(d.recording.metadata["gps_outside_lines"], [2, 5])
    (tmp_path / "gpsdata02.csv").write_text("\n".join([GPS_HEAD, gps[0], "22-Jul-2009 01:18:56,53.9",
                                                       "22-Jul-2009 01:18:40,53.9,-168.0",
                                                       "22-Jul-2009 1:1,53.9,-168.0"]) + "\n")
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p, format="furseal")
    assert [(b.line, b.reason) for b in e.value.bad_lines] == [
        (3, "2 fields, expected 3"),
        (4, "time 22-Jul-2009 01:18:40 is not after line 2"),
        (5, '"22-Jul-2009 1:1" is not a dd-Mon-yyyy hh:mm:ss time'),
    ]
    (tmp_path / "gpsdata02.csv").unlink()
    with pytest.raises(FormatError, match=r"no GPS file gpsdata02\.csv beside it"):
        navinterp.read(p, format="furseal")


def _calibrated(datasets):
    from dataclasses import replace

    from navinterp.calibration.magnetometer import fit_ellipsoid

    d = navinterp.read(datasets / "furseal-trackreconstruction/rawdata.csv", format="furseal")
    rec = d.recording
    raw = rec["magnetometer"].data
    cal = fit_ellipsoid(raw, "rawdata.csv magnetometer")
    calibrated = (raw - cal.hard_iron) @ np.asarray(cal.soft_iron).T
    rec.channels["magnetometer"] = replace(rec["magnetometer"], data=calibrated, unit="uT")
    rec.channels["accelerometer"] = replace(rec["accelerometer"], unit="m/s^2")  # reads about g in m/s² already
    return d, rec


def _low_pass(x, n=32):
    k = np.ones(n) / n
    return np.column_stack([np.convolve(x[:, i], k, "same") for i in range(x.shape[1])])


def test_real_recording_frame_dip_angle_and_pitch(datasets):
    """The body frame the reader gives passes the two gyro-less checks: the angle between the field
    and the specific force (2 s means) is the local dip, 65.9° down (the field points down in the
    Bering Sea, the accelerometer up at rest), everywhere; and the nose points down when the depth
    grows. As logged (both sensors' sway the same way) the dip is nowhere near constant."""
    _, rec = _calibrated(datasets)
    a, m = _low_pass(rec["accelerometer"].data), _low_pass(rec["magnetometer"].data)

    def dip_deg(a, m):
        c = np.sum(a * m, axis=1) / np.linalg.norm(a, axis=1) / np.linalg.norm(m, axis=1)
        return np.degrees(np.arcsin(np.clip(c, -1, 1)))

    dip = dip_deg(a, m)
    assert np.median(dip) == pytest.approx(-65.9, abs=3.0)
    iqr = np.subtract(*np.percentile(dip, [75, 25]))
    assert iqr < 10.0
    as_logged = dip_deg(a * [1, -1, 1], m)  # the accelerometer's sway the magnetometer's way
    assert np.subtract(*np.percentile(as_logged, [75, 25])) > 5 * iqr
    # pitch against the depth rate (1 Hz): nose-down (forward specific force < 0) while descending
    depth = rec["depth"].data
    ok = np.isfinite(depth)
    rate = np.convolve(np.gradient(depth[ok], rec.t[ok]), np.ones(5) / 5, "same")
    fwd = _low_pass(rec["accelerometer"].data, 16)[ok, 0] / 9.81
    assert np.corrcoef(rate, fwd)[0, 1] < -0.1
    assert np.median(fwd[rate > 0.3]) < -0.15 < 0.15 < np.median(fwd[rate < -0.3])


def test_real_recording_handedness_from_the_gps_fixes(datasets):
    """The frame and its mirror image (both sensors' sway negated) pass the dip and pitch checks
    alike; only the GPS tells them apart. Dead reckoning at a constant 1.5 m/s through all six
    fixes: the reader's frame leaves segment misfits of 190–620 m, its mirror image 1.5–6.7 km
    (the drift estimated from them 52.8 against 4030 m²/s)."""
    from dataclasses import replace

    from navinterp.estimate.methods import interpolate

    d, rec = _calibrated(datasets)
    opts = {"declination_deg": 10.23, "speed_m_s": 1.5}
    mine = interpolate(rec, d.fixes, "fit-tracks", **opts).metadata
    mirror = replace(rec, channels=dict(rec.channels))
    for name in ("accelerometer", "magnetometer"):
        mirror.channels[name] = replace(rec[name], data=rec[name].data * [1, -1, 1])
    theirs = interpolate(mirror, d.fixes, "fit-tracks", **opts).metadata
    mis = np.hypot(*np.asarray(mine["segment_misfit_m"]).T)
    mis_mirror = np.hypot(*np.asarray(theirs["segment_misfit_m"]).T)
    assert np.median(mis) < 0.4 * np.median(mis_mirror)
    assert mine["drift_m2_s"] < 0.05 * theirs["drift_m2_s"]
