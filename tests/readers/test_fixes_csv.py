"""The generic fixes CSV: local and geodetic positions, unknown axes, sigmas, malformed lines."""

from __future__ import annotations

import numpy as np
import pymap3d
import pytest

from navinterp import FormatError, LocalFrame, MalformedLinesError
from navinterp.readers.fixes_csv import read_fixes


def write(tmp_path, text, name="fixes.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_local_fixes_with_sigma_velocity_unknown_axis_and_labels(tmp_path):
    p = write(tmp_path, "# site: corridor\n"
              "t[s],x[m],y[cm],z[m],sigma[m],vx[m/s],vy[m/s],vz[m/s],sigma_v[m/s],label\n"
              "0,0,0,0,0.01,0,0,0,0.001,start\n"
              "16,10,50,,0.5,,,,,door\n"
              "38,0,0,nan,0.01,0,0,0,0.001,end\n")
    f = read_fixes(p)
    np.testing.assert_array_equal(f.t, [0, 16, 38])
    np.testing.assert_array_equal(f.position, [[0, 0, 0], [10, 0.5, np.nan], [0, 0, np.nan]])
    np.testing.assert_array_equal(f.sigma[1], [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(f.velocity[0], [0, 0, 0])
    assert np.isnan(f.velocity[1]).all() and np.isnan(f.velocity_sigma[1]).all()
    assert f.velocity_sigma[2, 1] == 0.001
    assert f.extra["label"].tolist() == ["start", "door", "end"]
    assert f.geodetic_origin is None and f.frame_name == "ENU"
    assert f.metadata["site"] == "corridor"


def test_geodetic_fixes_about_the_file_origin(tmp_path):
    p = write(tmp_path, "# origin: 47.3769, 8.5417, 408\n"
              "t[s],lat[deg],lon[deg],h[m],sigma_x[m],sigma_y[m],sigma_z[m]\n"
              "0,47.3769,8.5417,408,1,1,2\n"
              "60,47.3779,8.5437,,1,1,\n")
    f = read_fixes(p)
    assert (f.geodetic_origin.lat0, f.geodetic_origin.lon0, f.geodetic_origin.h0) == (47.3769, 8.5417, 408.0)
    e, n, _ = pymap3d.geodetic2enu(47.3779, 8.5437, 408.0, 47.3769, 8.5417, 408.0)
    np.testing.assert_allclose(f.position[1, :2], [e, n], rtol=0, atol=1e-9)
    assert 150 < e < 152 and 110 < n < 112  # 0.002 deg of longitude, 0.001 deg of latitude at 47.4 N
    assert np.isnan(f.position[1, 2])  # height unknown -> up unknown
    np.testing.assert_allclose(f.position[0], [0, 0, 0], atol=1e-9)
    np.testing.assert_array_equal(f.sigma[1], [1, 1, np.nan])
    assert f.metadata["origin_source"] == "file"


def test_geodetic_origin_defaults_to_first_fix_or_option(tmp_path):
    p = write(tmp_path, "t[s],lat[deg],lon[deg],h[m]\n5,40.0,-105.0,1600\n6,40.0001,-105.0,1601\n")
    f = read_fixes(p)
    assert f.metadata["origin_source"] == "first fix"
    assert (f.geodetic_origin.lat0, f.geodetic_origin.h0) == (40.0, 1600.0)
    assert f.position[1, 1] == pytest.approx(11.1, abs=0.05)  # 1e-4 deg of latitude ~ 11.1 m
    assert f.position[1, 2] == pytest.approx(1.0, abs=1e-3)
    g = read_fixes(p, origin=LocalFrame(40.0, -105.0, 1500.0))
    assert g.position[0, 2] == pytest.approx(100.0, abs=1e-3) and g.metadata["origin_source"] == "option"


def test_malformed_fixes_are_reported_by_line_and_column(tmp_path):
    text = ("t[s],x[m],y[m],z[m],sigma[m]\n"
            "0,0,0,0,1\n"
            "1,abc,0,0,1\n"        # line 3
            "2,1,1,1\n"            # line 4
            ",1,1,1,1\n"           # line 5: empty time
            "3,1,1,1,0\n"          # line 6: sigma 0
            "4,,,,1\n"             # line 7: nothing known
            "0,1,1,1,1\n"          # line 8: duplicate time
            "5,inf,1,1,1\n"        # line 9
            "6,1,2,3,1\n")
    p = write(tmp_path, text)
    with pytest.raises(MalformedLinesError) as e:
        read_fixes(p)
    assert [(b.line, b.field, b.reason) for b in e.value.bad_lines] == [
        (3, "x", '"abc" is not a number'),
        (4, None, "4 fields, expected 5"),
        (5, "t", "empty field"),
        (6, "sigma", "standard deviation 0 m must be at least 1e-06 m"),
        (7, None, "no coordinate or velocity is known at this fix"),
        (8, "t", "duplicate time 0.0 s after 0.0 s on line 2"),
        (9, "x", '"inf" is not a finite number'),
    ]
    f = read_fixes(p, on_bad_line="skip")
    np.testing.assert_array_equal(f.t, [0, 6])
    np.testing.assert_array_equal(f.metadata["line_numbers"], [2, 10])
    assert f.metadata["n_bad_lines"] == 7


def test_header_errors(tmp_path):
    with pytest.raises(FormatError, match=r"column 'x' has no unit; write x\[m\]"):
        read_fixes(write(tmp_path, "t[s],x,y[m]\n0,0,0\n"))
    with pytest.raises(FormatError, match="either as x,y,z or as lat,lon,h"):
        read_fixes(write(tmp_path, "t[s],x[m],y[m],lat[deg],lon[deg]\n0,0,0,1,1\n"))
    with pytest.raises(FormatError, match="origin:' must be 'lat, lon, h'"):
        read_fixes(write(tmp_path, "# origin: zurich\nt[s],lat[deg],lon[deg]\n0,1,1\n"))
    with pytest.raises(FormatError, match="velocity needs all of vx, vy, vz"):
        read_fixes(write(tmp_path, "t[s],x[m],y[m],vx[m/s]\n0,0,0,1\n"))
