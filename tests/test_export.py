"""Export: what write_recording / write_fixes write reads back identical; `navinterp convert` end to end."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import navinterp
from navinterp import Channel, Fixes, LocalFrame, NavinterpError, Recording
from navinterp.cli import main
from navinterp.export import write_fixes, write_recording
from navinterp.readers.fixes_csv import read_fixes


def assert_same(a: Recording, b: Recording) -> None:
    np.testing.assert_array_equal(a.t, b.t)
    assert list(a.channels) == list(b.channels)
    for name, ca in a.channels.items():
        cb = b[name]
        assert (ca.unit, ca.axes, ca.raw_unit) == (cb.unit, cb.axes, cb.raw_unit), name
        np.testing.assert_array_equal(ca.data, cb.data, err_msg=name)  # float64 exactly, NaN where NaN
        if ca.raw is None:
            assert cb.raw is None
        else:
            np.testing.assert_array_equal(ca.raw, cb.raw, err_msg=name)


def hand_made() -> Recording:
    rng = np.random.default_rng(7)
    n = 50
    t = np.cumsum(rng.uniform(0.009, 0.011, n))
    raw = rng.integers(0, 4096, (n, 3))
    temp = rng.normal(25, 1, n)
    temp[3] = np.nan
    return Recording(t, {
        "accelerometer": Channel("accelerometer", rng.normal(0, 3, (n, 3)), "m/s^2", ("x", "y", "z"), raw=raw,
                                 raw_unit="count"),
        "gyroscope": Channel("gyroscope", rng.normal(0, 1, (n, 3)) * 1e-7, "rad/s", ("x", "y", "z")),
        "magnetometer": Channel("magnetometer", rng.normal(0, 40, (n, 3)), "uT", ("x", "y", "z")),
        "temperature": Channel("temperature", temp, "degC"),
        "gas": Channel("gas", rng.integers(0, 4096, (n, 2)).astype(float), "count", ("1", "2")),
        "movement": Channel("movement", (rng.uniform(size=n) > 0.5).astype(float), "bool"),
    }, {"board": "bench", "note": "multi\nline", "rate_hz": 100.0, "big": np.arange(5000)})


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_hand_made_recording_round_trips(tmp_path, suffix):
    rec = hand_made()
    p = write_recording(rec, tmp_path / f"rec{suffix}")
    back = navinterp.read(p)
    assert back.recording.metadata["format"] == ("generic-csv" if suffix == ".csv" else "generic-parquet")
    assert_same(rec, back.recording)
    m = back.recording.metadata
    assert (m["board"], m["note"], m["rate_hz"]) == ("bench", "multi\nline", 100.0)
    assert m["omitted_metadata"] == ["big"]  # too long to write, and said so


def test_csv_header_is_si_with_raw_columns(tmp_path):
    p = write_recording(hand_made(), tmp_path / "rec.csv")
    lines = p.read_text().splitlines()
    assert lines[:2] == ["# board: bench", '# note: "multi\\nline"']
    header = next(ln for ln in lines if not ln.startswith("#"))
    assert header == ("t[s],acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2],acc_x_raw[count],acc_y_raw[count],acc_z_raw[count],"
                      "gyr_x[rad/s],gyr_y[rad/s],gyr_z[rad/s],mag_x[uT],mag_y[uT],mag_z[uT],temp[degC],gas_1[count],"
                      "gas_2[count],movement[bool]")


def test_real_broad_trial_round_trips(tmp_path, datasets):
    rec = navinterp.read(datasets / "broad/24_disturbed_tapping_A.hdf5").recording.select(slice(0, 5000))
    for suffix in (".csv", ".parquet"):
        back = navinterp.read(write_recording(rec, tmp_path / f"broad{suffix}")).recording
        assert_same(rec, back)
        assert back.metadata["description"] == rec.metadata["description"]
        assert back.metadata["original_format"] == "broad"


def test_real_board_log_and_gaitmap_round_trip(tmp_path, datasets):
    rec = navinterp.read(datasets / "gaitmap-example/imu_sample.csv").recording
    back = navinterp.read(write_recording(rec, tmp_path / "gait.csv")).recording
    assert_same(rec, back)
    np.testing.assert_array_equal(back.metadata["stride_borders"]["start"][:2], [364, 584])
    log = tmp_path / "walk.log"
    log.write_bytes(b"933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9\r\n" * 20)
    board = navinterp.read(log, rate=74.0).recording
    assert_same(board, navinterp.read(write_recording(board, tmp_path / "walk.csv")).recording)


def test_fixes_round_trip(tmp_path):
    frame = LocalFrame(47.3769, 8.5417, 408.0)
    f = Fixes(t=np.array([0.0, 16.5, 38.0]), position=np.array([[0, 0, 0], [10.1, 0.3, np.nan], [0, 0, 0.25]]),
              sigma=np.array([[0.01] * 3, [0.5, 0.5, np.nan], [0.01] * 3]),
              velocity=np.array([[0, 0, 0], [np.nan] * 3, [0, 0, 0]]), velocity_sigma=np.full((3, 3), 0.001),
              geodetic_origin=frame, extra={"quality": np.array([1.0, 2.0, 1.0]), "label": np.array(["a", "b", "c"])})
    p = write_fixes(f, tmp_path / "fixes.csv")
    assert p.read_text().splitlines()[0] == "# origin: 47.3769, 8.5417, 408.0"
    g = read_fixes(p)
    for k in ("t", "position", "sigma", "velocity", "velocity_sigma"):
        np.testing.assert_array_equal(getattr(f, k), getattr(g, k), err_msg=k)
    assert g.geodetic_origin == frame and g.frame_name == "ENU"
    np.testing.assert_array_equal(g.extra["quality"], [1, 2, 1])
    assert g.extra["label"].tolist() == ["a", "b", "c"]


def test_unknown_suffix_is_an_error(tmp_path):
    with pytest.raises(NavinterpError, match=r"use \.csv or \.parquet"):
        write_recording(hand_made(), tmp_path / "rec.txt")


def test_cli_convert_broad_end_to_end(tmp_path, datasets):
    src = datasets / "broad/02_undisturbed_slow_rotation_B.hdf5"
    out = tmp_path / "x.csv"
    res = CliRunner().invoke(main, ["convert", str(src), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert res.output.strip() == f"wrote {out}: 53240 samples, 4 channels"
    assert_same(navinterp.read(src).recording, navinterp.read(out).recording)
    res = CliRunner().invoke(main, ["convert", str(src), "-o", str(tmp_path / "y.parquet"), "--fixes-output",
                                    str(tmp_path / "f.csv")])
    assert res.exit_code != 0 and "holds no fixes to write" in res.output


def test_cli_convert_skip_bad_lines(tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("t[s],acc_x[g],acc_y[g],acc_z[g]\n0,0,0,1\n0.1,0,0\n0.2,0,0,1\n")
    res = CliRunner().invoke(main, ["convert", str(src), "-o", str(tmp_path / "out.csv")])
    assert res.exit_code != 0 and "line 3: 3 fields, expected 4" in str(res.exception)
    res = CliRunner().invoke(main, ["convert", str(src), "-o", str(tmp_path / "out.csv"), "--skip-bad-lines"])
    assert res.exit_code == 0, res.output
    back = navinterp.read(tmp_path / "out.csv").recording
    np.testing.assert_array_equal(back.t, [0.0, 0.2])
    assert back.metadata["original_n_bad_lines"] == 1
    assert back.metadata["original_bad_lines"] == ["line 3: 3 fields, expected 4"]
