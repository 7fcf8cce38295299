"""Board descriptions: the thesis defaults, and errors that name the file and key."""

from __future__ import annotations

import pytest

from navinterp import BoardDescription, FormatError
from navinterp.board import AXES


def test_thesis_board_constants():
    b = BoardDescription.thesis()
    assert b.n_columns == 12 and b.adc_max == 4095
    assert b.volts_per_count == 2.5 / 4096
    assert b.sensors["accelerometer"].columns == (3, 2, 4)
    assert b.sensors["gyroscope"].columns == (6, 5, 7)
    assert b.sensors["magnetometer"].columns == (10, 12, 11)
    zero = dict(zip(AXES, b.sensors["gyroscope"].zero_counts, strict=True))
    assert zero == {"x": 2039.0574, "y": 2178.4546, "z": 2048.2855}
    # ~140 counts per g
    assert 9.80665 / b.sensors["accelerometer"].scale_si_per_count == pytest.approx(140.0, rel=1e-4)
    # 0.66 mV/(deg/s) over 0.6103515625 mV/count
    deg = 3.141592653589793 / 180
    assert b.sensors["gyroscope"].scale_si_per_count == pytest.approx(0.6103515625 / 0.66 * deg, rel=1e-12)
    assert b.extra_columns == {"gas": (8, 9)}
    assert b.rate_hz is None


def test_bad_board_files_name_the_key(tmp_path):
    text = BoardDescription.thesis().source
    assert text.endswith("thesis.toml")
    p = tmp_path / "b.toml"
    p.write_text("[adc]\nbits = 12\nvolts_per_count = 'x'\n")
    with pytest.raises(FormatError, match=r"b.toml, field adc.volts_per_count: adc.volts_per_count must be a number"):
        BoardDescription.load(p)
    p.write_text("[adc]\nbits = 12\nvolts_per_count = 0.001\n[accelerometer]\ncolumns = { x = 1, y = 1, z = 3 }\n"
                 "scale_si_per_count = 1.0\n")
    with pytest.raises(FormatError, match=r"columns \[1\] are assigned to more than one channel"):
        BoardDescription.load(p)
    p.write_text("not = [toml")
    with pytest.raises(FormatError, match="not valid TOML"):
        BoardDescription.load(p)


def test_calibration_matrices_fitted_in_counts_are_applied(tmp_path):
    """A board file written by `navinterp calibrate` carries the magnetometer's soft iron and the
    accelerometer's K; reading a log with it applies them to (counts - zero)."""
    from importlib import resources

    import numpy as np

    import navinterp

    base = (resources.files("navinterp") / "boards" / "thesis.toml").read_text()
    board = tmp_path / "cal.toml"
    board.write_text(base + "\n[magnetometer.calibration]\nunit = \"count\"\n"
                     "soft_iron = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.5, 1.0]]\n"
                     "\n[accelerometer.calibration]\nunit = \"count\"\n"
                     "matrix = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.05]]\n")
    log = tmp_path / "x.log"
    log.write_text("933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9\r\n" * 3)
    plain = navinterp.read(log, rate=10.0, temperature_compensation=False).recording
    cal = navinterp.read(log, rate=10.0, board=board, temperature_compensation=False).recording
    m0 = plain["magnetometer"].data[0]  # counts - hard iron, scale 1
    np.testing.assert_allclose(cal["magnetometer"].data[0], [2 * m0[0], m0[1], 0.5 * m0[1] + m0[2]])
    a0 = plain["accelerometer"].raw[0] - np.array([2048.0, 2048.0, 2048.0])
    np.testing.assert_allclose(cal["accelerometer"].data[0], a0 * [0.1, 0.2, 0.05])
    assert any("calibration matrix" in c for c in cal.metadata["corrections"])
    bad = tmp_path / "bad.toml"
    bad.write_text(base + "\n[magnetometer.calibration]\nunit = \"count\"\nsoft_iron = [[1.0, 0.0], [0.0, 1.0]]\n")
    with pytest.raises(FormatError, match=r"magnetometer\.calibration\.soft_iron must be a finite 3x3 matrix"):
        BoardDescription.load(bad)


def test_axes_declared_by_name_are_converted(tmp_path):
    """`axes = "FRU"` (forward-right-up, left-handed): the SI values on forward-left-up (y negated),
    the raw counts as logged, and a note; a name that is not three axis letters names the key."""
    from importlib import resources

    import numpy as np

    import navinterp

    base = (resources.files("navinterp") / "boards" / "thesis.toml").read_text()
    board = tmp_path / "fru.toml"
    board.write_text(base.replace("frame = ", 'axes = "FRU"\nframe = ', 1))
    log = tmp_path / "x.log"
    log.write_text("933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9\r\n" * 3)
    plain = navinterp.read(log, rate=10.0)
    fru = navinterp.read(log, rate=10.0, board=board)
    for name in ("accelerometer", "gyroscope", "magnetometer"):
        np.testing.assert_allclose(fru.recording[name].data, plain.recording[name].data * [1.0, -1.0, 1.0])
        np.testing.assert_array_equal(fru.recording[name].raw, plain.recording[name].raw)
    assert any("axes FRU (left-handed) converted to forward-left-up" in n for n in fru.notes)
    board.write_text(base.replace("frame = ", 'axes = "FRX"\nframe = ', 1))
    with pytest.raises(FormatError, match=r"fru.toml, field axes: axes 'FRX'"):
        BoardDescription.load(board)
