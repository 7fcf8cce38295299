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
