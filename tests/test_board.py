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
