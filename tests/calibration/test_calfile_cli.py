"""Calibration file round trip and the `navinterp calibrate` command on board logs and BROAD."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from navinterp import BoardDescription
from navinterp.calibration import calfile, magnetometer
from navinterp.cli import run

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def board_log(path, temp_counts, gyro_counts, rng, n=3000):
    """A static thesis board log (12 hex columns, CRLF): temperature col 1, gyro y/x/z cols 5/6/7."""
    cols = np.tile([0x933, 0x7F5, 0x7F9, 0x840, 0, 0, 0, 0x224, 0x269, 0x58E, 0x7CC, 0x5D9], (n, 1))
    cols[:, 0] = np.round(temp_counts + rng.normal(0, 0.5, n))
    g = np.round(np.asarray(gyro_counts) + rng.normal(0, 1.5, (n, 3)))  # x, y, z
    cols[:, 4], cols[:, 5], cols[:, 6] = g[:, 1], g[:, 0], g[:, 2]
    path.write_bytes(("\r\n".join(",".join(f"{v:X}" for v in row) for row in cols) + "\r\n").encode())
    return path


def test_round_trip_keeps_values_and_stays_a_board(tmp_path):
    doc = calfile.load_document(None)
    cal = {"offset": np.array([1.5, 2.5, np.pi]), "offset_stderr": np.array([0.1, 0.2, 0.3]),
           "sources": ["a.log", "b.log"]}
    calfile.update(doc, "gyroscope", cal, {"zero_counts": calfile.axes_table([1.5, 2.5, 3])})
    calfile.write(doc, tmp_path / "b.toml")
    back = calfile.read_calibration(tmp_path / "b.toml")["gyroscope"]
    assert back["offset"] == [1.5, 2.5, np.pi] and back["offset_stderr"] == [0.1, 0.2, 0.3]
    assert back["sources"] == ["a.log", "b.log"]
    board = BoardDescription.load(tmp_path / "b.toml")
    assert board.sensors["gyroscope"].zero_counts == (1.5, 2.5, 3.0)
    assert board.sensors["accelerometer"].temperature_coefficient == 1.6042417e-5  # untouched keys kept


def test_calibrate_gyro_from_three_board_logs(tmp_path):
    rng = np.random.default_rng(0)
    true = np.array([2039.06, 2178.45, 2048.29])
    files = [str(board_log(tmp_path / f"o{i}.log", 2261, true, rng)) for i in range(3)]
    assert run(["calibrate", "gyro", *files, "--rate", "74.45", "-o", str(tmp_path / "g.toml")]) == 0
    cal = calfile.read_calibration(tmp_path / "g.toml")["gyroscope"]
    off, se = np.array(cal["offset"]), np.array(cal["offset_stderr"])
    assert np.all(np.abs(off - true) < 4 * se + 0.01) and np.all(se < 0.1)
    assert cal["sources"] == files
    assert BoardDescription.load(tmp_path / "g.toml").sensors["gyroscope"].zero_counts == pytest.approx(tuple(off))
    # white noise 1.5 counts per sample at 74.45 Hz: density 1.5/√74.45 counts/√Hz (plus rounding)
    dens = np.hypot(1.5, np.sqrt(1 / 12)) / np.sqrt(74.45)
    assert np.allclose(cal["white_noise_density"], dens, rtol=0.1)


def test_calibrate_temperature_from_indoor_outdoor_logs(tmp_path):
    rng = np.random.default_rng(1)
    g_in = np.array([2039.0, 2169.0, 2048.0])
    g_out = g_in / (1 + 2.6652104e-5 * (1463 - 2261.0136))  # the thesis model
    a = board_log(tmp_path / "in.log", 2261, g_in, rng)
    b = board_log(tmp_path / "out.log", 1463, g_out, rng)
    assert run(["calibrate", "temperature", str(a), str(b), "--rate", "74.45", "-o", str(tmp_path / "t.toml")]) == 0
    cal = calfile.read_calibration(tmp_path / "t.toml")["gyroscope"]
    assert abs(cal["temperature_coefficient"] - 2.6652104e-5) < 3 * cal["temperature_coefficient_stderr"]
    assert cal["temperature_coefficient_stderr"] < 1e-6
    assert BoardDescription.load(tmp_path / "t.toml").sensors["gyroscope"].temperature_coefficient == \
        cal["temperature_coefficient"]


def test_calibrate_magnetometer_on_broad_writes_what_the_fit_gives(tmp_path, datasets, capsys):
    h5py = pytest.importorskip("h5py")
    f = datasets / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
    assert run(["calibrate", "magnetometer", str(f), "-o", str(tmp_path / "m.toml")]) == 0
    with open(tmp_path / "m.toml", "rb") as fh:
        cal = tomllib.load(fh)["magnetometer"]["calibration"]
    with h5py.File(f) as h:
        c = magnetometer.fit_ellipsoid(h["imu_mag"][:])
    np.testing.assert_allclose(cal["hard_iron"], c.hard_iron, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cal["soft_iron"], c.soft_iron, rtol=1e-9)
    assert cal["field_strength"] == pytest.approx(44.78, abs=0.05) and cal["unit"] == "uT"
    # a recording without rotation: exit code 2, the file named, nothing written
    g = datasets / "broad" / "11_undisturbed_slow_translation_B.hdf5"
    assert run(["calibrate", "magnetometer", str(g), "-o", str(tmp_path / "x.toml")]) == 2
    assert "11_undisturbed_slow_translation_B.hdf5" in capsys.readouterr().err
    assert not (tmp_path / "x.toml").exists()
