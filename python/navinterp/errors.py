"""Errors that tell the user which file, line and field is wrong, and why."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path


class NavinterpError(ValueError):
    """Base class of navinterp's input errors."""


@dataclass(frozen=True)
class BadLine:
    """One malformed input line: 1-based line number, reason, and optional field name/number."""

    line: int
    reason: str
    field: str | None = None
    truncated: str | None = None  # "first"/"last" when dropped as cut off by the logger

    def __str__(self) -> str:
        where = f"line {self.line}" + (f", field {self.field}" if self.field else "")
        tail = f" (truncated {self.truncated} line, dropped)" if self.truncated else ""
        return f"{where}: {self.reason}{tail}"


class FormatError(NavinterpError):
    """A file is not what its reader expects. Names the file and, where known, line and field."""

    def __init__(self, path: str | Path, reason: str, line: int | None = None, field: str | None = None):
        self.path = str(path)
        self.reason = reason
        self.line = line
        self.field = field
        where = self.path
        if line is not None:
            where += f", line {line}"
        if field is not None:
            where += f", field {field}"
        super().__init__(f"{where}: {reason}")


class MalformedLinesError(NavinterpError):
    """Strict reading stopped at malformed lines; `bad_lines` lists the first of them."""

    def __init__(self, path: str | Path, bad_lines: Sequence[BadLine], hint: str = "", message: str | None = None):
        self.path = str(path)
        self.bad_lines = list(bad_lines)
        shown = "; ".join(str(b) for b in self.bad_lines[:10])
        more = f" (and {len(self.bad_lines) - 10} more)" if len(self.bad_lines) > 10 else ""
        super().__init__(message or f"{self.path}: malformed lines: {shown}{more}{hint}")


class MissingTimeBaseError(NavinterpError):
    """A recording without time stamps needs a sample rate or a duration."""
