"""The thesis sensor board's hex log (DIGEST "The sensor board"): parsed in the Rust core.

The log has no time stamps: the sample period comes from `rate` (Hz), `duration` (s; the
thesis's Δt = duration / number of samples) or the board description's `rate_hz`. Samples keep
the time of their line, so a dropped interior line leaves a gap rather than shifting later samples.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import _core
from ..board import BoardDescription
from ..corrections.temperature import ad22103_celsius
from ..errors import BadLine, FormatError, MalformedLinesError, MissingTimeBaseError
from ..model import Channel, Dataset, Recording
from . import check_on_bad_line, head_text, register

_LINE = re.compile(r"^\s*[0-9A-Fa-f]{1,4}(,[0-9A-Fa-f]{1,4}){11}\r?$")
_AXES = ("x", "y", "z")


def _sniff(path: Path) -> bool:
    lines = head_text(path).splitlines()
    # the first line may be truncated; look at the next complete ones
    body = ([ln for ln in lines[1:-1] if ln.strip()] or lines[:1])[:10]
    # a few malformed lines must not hide the format: the reader reports them
    return bool(body) and sum(bool(_LINE.match(ln)) for ln in body) >= 0.6 * len(body)


def _bad_line(t: tuple) -> BadLine:
    line, reason, truncated = t
    return BadLine(line=int(line), reason=str(reason), truncated=truncated)


def check_time_base(path: Path, rate: float | None, duration: float | None, board: BoardDescription) -> None:
    """Refuse a missing or contradictory time base before reading a possibly huge file."""
    if rate is not None and duration is not None:
        raise MissingTimeBaseError(f"{path}: give either a sample rate or a duration, not both")
    if rate is not None and (not np.isfinite(rate) or rate <= 0):
        raise MissingTimeBaseError(f"{path}: sample rate must be a positive number of Hz, got {rate}")
    if duration is not None and (not np.isfinite(duration) or duration <= 0):
        raise MissingTimeBaseError(f"{path}: duration must be a positive number of seconds, got {duration}")
    if rate is None and duration is None and not board.rate_hz:
        raise MissingTimeBaseError(
            f"{path}: a board log has no time stamps: give its sample rate (--rate HZ) or its duration "
            f"(--duration S), or set rate_hz in the board description ({board.source})"
        )


def sample_period(
    line_numbers: np.ndarray, rate: float | None, duration: float | None, board: BoardDescription
) -> tuple[float, str]:
    """Seconds per line (checked by `check_time_base`), and a sentence saying where it came from."""
    if rate is not None:
        return 1.0 / rate, f"sample rate {rate:g} Hz given"
    if duration is not None:
        n_periods = int(line_numbers[-1] - line_numbers[0] + 1)
        return duration / n_periods, f"duration {duration:g} s over {n_periods} sample lines"
    assert board.rate_hz, "check_time_base refuses a board without a rate when none is given"
    return 1.0 / board.rate_hz, f"sample rate {board.rate_hz:g} Hz from board description {board.source}"


@register("board-log", "thesis sensor-board log: 12 hexadecimal ADC counts per line, no time stamps", _sniff)
def read_board_log(
    path: str | Path,
    *,
    rate: float | None = None,
    duration: float | None = None,
    board: BoardDescription | str | Path | None = None,
    on_bad_line: str = "strict",
    temperature_compensation: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> Dataset:
    """Read a board log. `on_bad_line`: "strict" (error naming the first bad lines) or "skip"
    (drop them; their line numbers and reasons are in `metadata["bad_lines"]`).
    `progress(bytes_done, bytes_total)` is called as the file is read."""
    path = Path(path)
    if not isinstance(board, BoardDescription):
        board = BoardDescription.load(board)
    if board.n_columns != _core.BOARD_LOG_COLUMNS:
        raise FormatError(board.source, f"the board-log reader reads {_core.BOARD_LOG_COLUMNS} columns; "
                                        f"this board description has {board.n_columns}")
    check_on_bad_line(on_bad_line)
    check_time_base(path, rate, duration, board)
    try:
        parsed = _core.parse_board_log(str(path), on_bad_line == "skip", progress)
    except _core.BoardLogError as e:
        message, bad = e.args
        lines = [_bad_line(b) for b in bad]
        if "strict" in message:
            raise MalformedLinesError(path, lines, hint="; use skip mode (--skip-bad-lines) to drop and report "
                                      "them") from None
        # no sample at all: an empty file has no line to name, else the lines and why they are bad
        if not lines:
            raise MalformedLinesError(path, lines, message=f"{path}: empty file (0 bytes): a board log needs at "
                                      "least one sample line") from None
        shown = "; ".join(str(b) for b in lines[:10])
        raise MalformedLinesError(path, lines, message=f"{path}: no valid sample line: {shown}") from None
    counts: np.ndarray = parsed["counts"]
    line_numbers: np.ndarray = parsed["line_numbers"]
    dt, time_base = sample_period(line_numbers, rate, duration, board)
    t = (line_numbers - line_numbers[0]).astype(np.float64) * dt

    channels: dict[str, Channel] = {}
    corrections = []
    temp_counts = None
    if board.temperature is not None:
        raw_t = counts[:, board.temperature.column - 1]
        temp_counts = raw_t.astype(np.float64)
        channels["temperature"] = Channel(
            "temperature", ad22103_celsius(temp_counts, board.temperature, board.volts_per_count), "degC",
            raw=raw_t, raw_unit="count", saturated=(raw_t == 0) | (raw_t == board.adc_max),
        )
    for name, s in board.sensors.items():
        raw = counts[:, [c - 1 for c in s.columns]]
        comp = None
        if temperature_compensation and s.temperature_coefficient and board.temperature is not None:
            comp = (board.temperature.column, s.temperature_coefficient, board.temperature.calibration_counts)
            corrections.append(f"{name}: linear temperature compensation, coefficient "
                               f"{s.temperature_coefficient:g} per count about "
                               f"{board.temperature.calibration_counts:g} counts")
        si = s.convert(counts, comp)
        if s.matrix is not None:
            corrections.append(f"{name}: calibration matrix from {board.source} applied")
        if board.axes:  # declared axes (e.g. FRU): the SI values on forward-left-up, raw counts as logged
            from .axes import to_body

            si = to_body(si, board.axes)
        channels[name] = Channel(name, si, s.unit, _AXES, raw=raw, raw_unit="count",
                                 saturated=(raw == 0) | (raw == board.adc_max))
    for name, cols in board.extra_columns.items():
        raw = counts[:, [c - 1 for c in cols]]
        channels[name] = Channel(name, raw.astype(np.float64), "count", tuple(str(i + 1) for i in range(len(cols))),
                                 raw=raw, raw_unit="count", saturated=(raw == 0) | (raw == board.adc_max))

    bad = [_bad_line(b) for b in parsed["bad_lines"]]
    meta = {
        "source": str(path),
        "format": "board-log",
        "board": board.name,
        "board_source": board.source,
        "time_base": time_base,
        "n_lines": int(parsed["n_lines"]),
        "n_bytes": int(parsed["n_bytes"]),
        "bad_lines": bad,
        "n_bad_lines": int(parsed["n_bad_lines"]),
        "corrections": corrections,
        "line_numbers": line_numbers,
    }
    mag = board.sensors.get("magnetometer")
    if mag is not None and any(mag.zero_counts):
        # the description states the magnetometer's zero levels (its hard iron, Table 4.3 on the
        # thesis board): the counts point along the field, the heading can be taken from them
        meta["magnetometer_hard_iron_corrected"] = True
    notes = [str(b) for b in bad[:10]]
    if board.axes:
        from .axes import conversion_note

        note = conversion_note(board.axes, list(board.sensors))
        if note:
            notes.append(f"{note} (board description {board.source}; raw counts as logged)")
            corrections.append(note)
    if parsed["n_bad_lines"] > 10:
        notes.append(f"... {parsed['n_bad_lines'] - 10} more malformed lines")
    return Dataset(recording=Recording(t, channels, meta), notes=notes)
