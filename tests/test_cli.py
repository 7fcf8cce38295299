"""The navinterp command line: info on a board log, errors as one line with exit code 2."""

from __future__ import annotations

from navinterp.cli import run

SAMPLE = "933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9"


def test_info_on_a_board_log(tmp_path, capsys):
    p = tmp_path / "walk.log"
    sat = "933,FFF,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9"
    p.write_bytes(("7CC,5D9\r\n" + (SAMPLE + "\r\n") * 99 + sat + "\r\n").encode())
    assert run(["info", str(p), "--duration", "10"]) == 0
    out = capsys.readouterr().out
    assert "format:      board-log (board thesis-2006)" in out
    assert "samples:     100" in out
    assert "sample rate: 10.000 Hz" in out
    assert "time base:   duration 10 s over 100 sample lines" in out
    assert "bad lines:   1" in out
    assert "line 1: 2 fields, expected 12 (truncated first line, dropped)" in out
    assert "accelerometer.y" in out and "SATURATED: 1 samples" in out


def test_errors_are_one_line_with_exit_code_2(tmp_path, capsys):
    p = tmp_path / "bad.log"
    p.write_bytes(((SAMPLE + "\n") * 3 + "933,7F5\n" + SAMPLE + "\n").encode())
    assert run(["info", str(p), "--rate", "74"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"navinterp: error: {p}: malformed lines: line 4: 2 fields, expected 12" in err
    assert run(["info", str(p)]) == 2
    assert "--rate HZ" in capsys.readouterr().err
    # skip mode goes on and reports the line
    assert run(["info", str(p), "--rate", "74", "--skip-bad-lines"]) == 0
    out = capsys.readouterr().out
    assert "samples:     4" in out and "line 4: 2 fields, expected 12" in out


def test_info_on_an_rtklib_pos(datasets, capsys):
    pos = datasets / "rtklib-gnss-imu" / "walk_0827" / "gnss_1730_sf.pos"
    assert run(["info", str(pos)]) == 0
    out = capsys.readouterr().out
    assert "format:      rtklib-pos (fixes)" in out
    assert "epochs:      536" in out
    assert "time span:   t = 0.000 .. 133.750 s (133.750 s)" in out and "2025/08/28 17:30:39.749 GPST" in out
    assert "interval:    median 0.250 s (4 Hz)" in out
    assert "quality:     Q=1 (fix) 349, Q=2 (float) 187" in out
    assert "sigma horiz: 0.014 / 0.014 / 0.014 / 0.016 m" in out
    assert "gaps:        0 longer" in out


def test_info_on_a_fixes_csv_with_gaps_and_missing_sigma(tmp_path, capsys):
    p = tmp_path / "fixes.csv"
    rows = [f"{t:g},{t:g},0,,{'' if t == 3 else 0.5}" for t in (0, 1, 2, 3, 10, 11, 12, 30, 31)]
    p.write_text("t[s],x[m],y[m],z[m],sigma[m]\n" + "\n".join(rows) + "\n")
    assert run(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "format:      generic-fixes-csv (fixes)" in out
    assert "epochs:      9" in out and "time span:   t = 0.000 .. 31.000 s (31.000 s)" in out
    assert "positions:   x 9, y 9, z 0 of 9 known" in out
    assert "sigma horiz: 0.7071 / 0.7071 / 0.7071 / 0.7071 m (min / median / 95% / max), 1 fixes state none" in out
    assert "sigma vert:  no fix gives z" in out
    assert "gaps:        2 longer than 3x the median interval" in out
    assert "  3.000 .. 10.000 s (7.000 s)" in out and "  12.000 .. 30.000 s (18.000 s)" in out
    # reader options do not apply to fixes
    assert run(["info", str(p), "--rate", "10"]) == 2


def test_an_interrupt_wrapped_by_an_import_is_an_abort():
    """Ctrl-C during a class body's __set_name__ (narwhals, imported by plotly) arrives as a
    RuntimeError caused by the KeyboardInterrupt: one line "aborted", exit 1, no traceback."""
    from navinterp.cli import _interrupted

    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as k:
            raise RuntimeError("Error calling __set_name__") from k
    except RuntimeError as wrapped:
        assert _interrupted(wrapped)
    assert not _interrupted(RuntimeError("a bug"))
