"""Errors that tell the user which file, line and field is wrong, and why."""

from __future__ import annotations

import sys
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


REINTERRUPT_DELAY_S = 0.01  # after the hook has returned (Python switches threads every 5 ms)


def interrupt_again_when_unraisable(unraisable: sys.UnraisableHookArgs) -> None:
    """`sys.unraisablehook` for the command line: a Ctrl-C that lands in a callback Python cannot
    raise from (an import lock's weakref callback while a module loads) is printed as "Exception
    ignored in …" with a traceback, and the command then carries on as if it had not been
    interrupted. Raise it again in the main thread instead, where the command line turns it into
    "aborted"; everything else goes to Python's own hook. Raised from here it would land in this
    hook and be ignored again, so a timer thread raises it once the hook has returned."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt):
        import _thread
        import threading

        timer = threading.Timer(REINTERRUPT_DELAY_S, _thread.interrupt_main)
        timer.daemon = True
        timer.start()
        return
    sys.__unraisablehook__(unraisable)
