"""The generic recording CSV/Parquet reader: units to SI, column roles, malformed lines by number."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import navinterp
from navinterp import FormatError, MalformedLinesError

HEADER = ("t[s],acc_x[g],acc_y[g],acc_z[g],gyr_x[deg/s],gyr_y[deg/s],gyr_z[deg/s],mag_x[nT],mag_y[nT],mag_z[nT],"
          "temp[degC]")


def write(tmp_path, text, name="rec.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_example_converts_to_si_and_keeps_raw_extras_and_metadata(tmp_path):
    p = write(tmp_path, "# board: bench rig\n# rate_hz: 100\n# a free comment\n"
              "t[ms],acc_x[g],acc_y[g],acc_z[g],gyro_x[deg/s],gyro_y[deg/s],gyro_z[deg/s],temp[degC],"
              "acc_x_raw[count],acc_y_raw[count],acc_z_raw[count],quat_w[1],quat_x[1],label\n"
              "0,0,0.5,1,90,0,-180,21.5,2048,2118,2188,1,0,7\n"
              "10,0,0.5,1,90,0,-180,,2048,2118,2188,1,0,8\n"
              "25,0,0.5,1,90,0,-180,21.75,2049,2118,2188,0.5,0.5,9\n")
    assert navinterp.detect_format(p) == "generic-csv"
    rec = navinterp.read(p).recording
    np.testing.assert_array_equal(rec.t, [0.0, 0.01, 0.025])
    np.testing.assert_array_equal(rec["accelerometer"].data[0], [0.0, 0.5 * 9.80665, 9.80665])
    assert rec["accelerometer"].unit == "m/s^2"
    np.testing.assert_allclose(rec["gyroscope"].data[0], [math.pi / 2, 0.0, -math.pi], rtol=1e-15)
    assert rec["gyroscope"].unit == "rad/s"
    # an empty optional scalar field is NaN, not a dropped line
    np.testing.assert_array_equal(rec["temperature"].data, [21.5, np.nan, 21.75])
    raw = rec["accelerometer"].raw
    assert raw.dtype.kind == "i" and raw.tolist()[2] == [2049, 2118, 2188]
    assert rec["accelerometer"].raw_unit == "count"
    # other columns kept: quat_w/quat_x share base and unit -> one vector channel; label alone
    assert rec["quat"].axes == ("w", "x") and rec["quat"].unit == "1"
    np.testing.assert_array_equal(rec["quat"].data[2], [0.5, 0.5])
    np.testing.assert_array_equal(rec["label"].data, [7, 8, 9])
    assert rec.metadata["board"] == "bench rig" and rec.metadata["rate_hz"] == 100
    assert rec.metadata["comments"] == ["a free comment"]
    np.testing.assert_array_equal(rec.metadata["line_numbers"], [5, 6, 7])


def test_units_by_option_and_missing_unit_names_the_column(tmp_path):
    body = "t,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,1,0,0,0,0,1\n0.5,1,0,0,0,0,1\n"
    p = write(tmp_path, body)
    rec = navinterp.read(p, units={"t": "s", "acc": "g", "gyr": "deg/s"}).recording
    assert rec["accelerometer"].data[1, 0] == 9.80665
    assert rec["gyroscope"].data[0, 2] == pytest.approx(math.pi / 180, rel=1e-15)
    with pytest.raises(FormatError, match=r"column 'gyr_x' has no unit") as e:
        navinterp.read(p, units={"t": "s", "acc": "g"})
    assert e.value.field == "gyr_x"
    with pytest.raises(FormatError, match=r"'acc_x' declares unit 'g' in the header but 'm/s\^2'"):
        navinterp.read(write(tmp_path, HEADER + "\n" + "0" + ",1" * 10 + "\n", "b.csv"), units={"acc": "m/s^2"})
    with pytest.raises(FormatError, match=r"unit 'furlong' is not a unit of acceleration"):
        navinterp.read(write(tmp_path, "t[s],acc_x[furlong],acc_y[g],acc_z[g]\n0,1,1,1\n", "c.csv"))


def test_incomplete_vector_and_missing_time_are_errors(tmp_path):
    p = write(tmp_path, "t[s],acc_x[g],acc_y[g]\n0,1,1\n")
    with pytest.raises(FormatError, match="needs all three axes acc_x, acc_y, acc_z; missing acc_z"):
        navinterp.read(p, format="generic-csv")
    p = write(tmp_path, "when[s],acc_x[g],acc_y[g],acc_z[g]\n0,1,1,1\n", "b.csv")
    with pytest.raises(FormatError, match="exactly one time column"):
        navinterp.read(p, format="generic-csv")
    p = write(tmp_path, "t[s],acc_x[g],acc_y[g],acc_z[g],acc_x_raw[count]\n0,1,1,1,5\n", "c.csv")
    with pytest.raises(FormatError, match="missing acc_y_raw, acc_z_raw"):
        navinterp.read(p)


BAD = [
    HEADER,
    "0.00,0,0,1,0,0,0,20000,0,-40000,20",
    "0.01,0,0,1,0,0,0,20000,0,-40000",          # line 3: 10 fields
    "0.02,0,0,1,0,x1,0,20000,0,-40000,20",      # line 4: not a number
    "0.03,0,,1,0,0,0,20000,0,-40000,20",        # line 5: empty required field
    "0.04,0,0,1,0,0,0,nan,0,-40000,20",         # line 6: NaN in a required channel
    "0.05,0,0,1,0,0,0,20000,0,-40000,20",
    "0.05,0,0,1,0,0,0,20000,0,-40000,20",       # line 8: duplicate time
    "0.045,0,0,1,0,0,0,20000,0,-40000,20",      # line 9: time goes back
    "",                                         # line 10: empty line
    "0.06,0,0,1,0,0,0,20000,0,-40000,",         # line 11: empty temperature is allowed
]


def test_strict_mode_names_lines_fields_and_reasons(tmp_path):
    p = write(tmp_path, "\n".join(BAD) + "\n")
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p)
    got = [(b.line, b.field, b.reason) for b in e.value.bad_lines]
    assert got == [
        (3, None, "10 fields, expected 11"),
        (4, "gyr_y", '"x1" is not a number'),
        (5, "acc_y", "empty field in a required column"),
        (6, "mag_x", 'value "nan" is not finite in a required column'),
        (8, "t", "duplicate time 0.05 s after 0.05 s on line 7"),
        (9, "t", "time goes back: 0.045 s after 0.05 s on line 7"),
        (10, None, "empty line"),
    ]
    assert str(p) in str(e.value) and "line 4, field gyr_y" in str(e.value)


def test_skip_mode_drops_and_reports(tmp_path):
    p = write(tmp_path, "\n".join(BAD) + "\n")
    d = navinterp.read(p, on_bad_line="skip")
    rec = d.recording
    np.testing.assert_array_equal(rec.t, [0.0, 0.05, 0.06])
    np.testing.assert_array_equal(rec.metadata["line_numbers"], [2, 7, 11])
    assert rec.metadata["n_bad_lines"] == 7
    assert [b.line for b in rec.metadata["bad_lines"]] == [3, 4, 5, 6, 8, 9, 10]
    np.testing.assert_array_equal(rec["magnetometer"].data[0], [20.0, 0.0, -40.0])  # nT -> uT
    assert np.isnan(rec["temperature"].data[2])
    assert d.notes[0] == "line 3: 10 fields, expected 11"


def test_sniff_leaves_other_formats_alone(tmp_path, datasets):
    fixes = write(tmp_path, "t[s],x[m],y[m],z[m]\n0,0,0,0\n", "fixes.csv")
    assert not navinterp.FORMATS["generic-csv"].sniff(fixes)
    for f in ("gaitmap-example/imu_sample.csv", "gaitmap-example/mocap_sample.csv",
              "broad/02_undisturbed_slow_rotation_B.hdf5"):
        assert not navinterp.FORMATS["generic-csv"].sniff(datasets / f), f
        assert not navinterp.FORMATS["generic-parquet"].sniff(datasets / f), f
    log = write(tmp_path, "933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9\n" * 5, "walk.log")
    assert navinterp.detect_format(log) == "board-log"


def test_parquet_units_from_names_and_field_metadata(tmp_path):
    fields = [pa.field("t[s]", pa.float64()),
              pa.field("acc_x", pa.float64(), metadata={"unit": "g"}),
              pa.field("acc_y", pa.float64(), metadata={"unit": "g"}),
              pa.field("acc_z", pa.float64(), metadata={"unit": "g"}),
              pa.field("depth[cm]", pa.float64())]
    cols = [[0.0, 0.1, 0.2, 0.3], [0.0, 1.0, None, 0.5], [0.0] * 4, [1.0] * 4, [150.0, None, 20.0, 30.0]]
    table = pa.Table.from_arrays([pa.array(c, pa.float64()) for c in cols],
                                 schema=pa.schema(fields, metadata={"site": "pool"}))
    p = tmp_path / "rec.parquet"
    pq.write_table(table, p)
    assert navinterp.detect_format(p) == "generic-parquet"
    with pytest.raises(MalformedLinesError) as e:
        navinterp.read(p)
    assert [(b.line, b.field, b.reason) for b in e.value.bad_lines] == [
        (3, "acc_x", "empty (null) value in a required column")]
    rec = navinterp.read(p, on_bad_line="skip").recording
    np.testing.assert_array_equal(rec.t, [0.0, 0.1, 0.3])
    np.testing.assert_array_equal(rec["accelerometer"].data[:, 0], [0.0, 9.80665, 0.5 * 9.80665])
    np.testing.assert_array_equal(rec["depth"].data, [1.5, np.nan, 0.3])  # cm -> m; null optional -> NaN
    assert rec.metadata["site"] == "pool"
    np.testing.assert_array_equal(rec.metadata["row_numbers"], [1, 2, 4])


def test_the_documented_examples_read(tmp_path):
    """docs/formats.md's examples are what the readers accept (kept in step with the code)."""
    from navinterp.readers.fixes_csv import read_fixes

    doc = (Path(__file__).resolve().parents[2] / "docs" / "formats.md").read_text()
    blocks = [body for lang, body in re.findall(r"```(\w*)\n(.*?)```", doc, re.S) if not lang]
    rec = navinterp.read(write(tmp_path, blocks[0])).recording
    assert len(rec) == 3 and rec.metadata["board"] == "bench rig 2"
    np.testing.assert_array_equal(rec["accelerometer"].raw[1], [2050, 2044, 3420])
    assert np.isnan(rec["temperature"].data[2])
    local = read_fixes(write(tmp_path, blocks[1], "local.csv"))
    assert local.extra["label"].tolist() == ["start", "door", "end"] and np.isnan(local.position[1, 2])
    geo = read_fixes(write(tmp_path, blocks[2], "geo.csv"))
    assert geo.metadata["origin_source"] == "file" and geo.velocity_sigma[0, 0] == 0.05
