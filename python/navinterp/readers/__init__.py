"""Readers: each file format has one module that turns a file into a `Dataset`
(a Recording, plus the Fixes and Reference the file holds).

`read(path)` detects the format from the file's content (or takes `format=`); `FORMATS` lists them.
Every reader reports malformed input with the file, line and field, and drops nothing silently.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import FormatError
from ..model import Dataset


@dataclass(frozen=True)
class FormatInfo:
    """A registered file format: its name (`--format`), a description, its reader (path →
    `Dataset`) and its content check (path → whether the file looks like this format)."""

    name: str
    description: str
    read: Callable[..., Dataset]
    sniff: Callable[[Path], bool]


FORMATS: dict[str, FormatInfo] = {}


def register(name: str, description: str, sniff: Callable[[Path], bool]):
    """Decorator that adds a reader function to `FORMATS`."""

    def deco(fn: Callable[..., Dataset]) -> Callable[..., Dataset]:
        FORMATS[name] = FormatInfo(name, description, fn, sniff)
        return fn

    return deco


def check_on_bad_line(on_bad_line: str) -> None:
    """The one check of every reader's `on_bad_line` option."""
    if on_bad_line not in ("strict", "skip"):
        raise ValueError(f"on_bad_line must be 'strict' or 'skip', got {on_bad_line!r}")


def head_text(path: Path, n_bytes: int = 4096) -> str:
    """The first bytes of a file as text (for sniffing); empty if unreadable or binary."""
    try:
        with open(path, "rb") as f:
            data = f.read(n_bytes)
    except OSError:
        return ""
    if b"\x00" in data:
        return ""
    return data.decode("utf-8-sig", errors="replace")  # a byte-order mark is not part of the text


def detect_format(path: str | Path) -> str:
    """The name of the registered format (a key of `FORMATS`) whose content check accepts the file
    at `path`; a `FormatError` when none does (or the path is missing or a folder)."""
    p = Path(path)
    if not p.exists():
        raise FormatError(p, "no such file")
    if p.is_dir():
        raise FormatError(p, "is a directory, not a recording file")
    hits = [f.name for f in FORMATS.values() if f.sniff(p)]
    if not hits:
        names = ", ".join(FORMATS)
        raise FormatError(p, f"format not recognised; give one with --format (one of: {names})")
    return hits[0]


def read(path: str | Path, format: str | None = None, **options) -> Dataset:
    """Read a recording file into a Dataset. `options` are the reader's own (see `FORMATS[...]`)."""
    p = Path(path)
    name = format or detect_format(p)
    try:
        info = FORMATS[name]
    except KeyError:
        raise FormatError(p, f"unknown format {name!r}; formats are {', '.join(FORMATS)}") from None
    if not p.exists():
        raise FormatError(p, "no such file")
    ds = info.read(p, **options)
    from ..model import gap_note

    note = gap_note(ds.recording.t)
    if note is not None:
        ds.notes.append(note)
    return ds


def fixes_file_kind(path: str | Path) -> str | None:
    """"rtklib-pos" or "generic-fixes-csv" when the file is a fixes file (an RTKLIB solution: `%`
    header; a CSV with a time column and x/y or lat/lon, no sensor columns), else None."""
    lines = [ln for ln in head_text(Path(path)).splitlines() if ln.strip()]
    if not lines:
        return None
    if lines[0].startswith("%"):
        return "rtklib-pos"
    header = next((ln for ln in lines if not ln.lstrip().startswith("#")), "")
    names = {cell.split("[")[0].strip().lower() for cell in header.split(",")}
    from .generic_csv import TIME_NAMES, VECTOR_PREFIXES

    sensors = any(n.split("_")[0] in VECTOR_PREFIXES for n in names)
    if names & set(TIME_NAMES) and ({"x", "y"} <= names or {"lat", "lon"} <= names) and not sensors:
        return "generic-fixes-csv"
    return None


def read_fixes(path: str | Path, *, recording=None, origin=None, on_bad_line: str = "strict"):
    """Fixes from a file: an RTKLIB solution (`.pos`, `%` header) or the generic fixes CSV
    (docs/formats.md). RTKLIB times are put on `recording`'s time base when it carries
    `metadata["epoch_gpst"]` (the rtklib IMU reader sets it); generic CSV times are seconds on the
    recording's time base already. `origin` (lat, lon[, h]) fixes the ENU origin of geodetic fixes."""
    from ..model import LocalFrame

    p = Path(path)
    if not p.is_file():
        raise FormatError(p, "no such file")
    first = next((ln for ln in head_text(p).splitlines() if ln.strip()), "")
    if first.startswith("%"):
        from .rtklib import read_rtklib_pos

        frame = origin if origin is None or isinstance(origin, LocalFrame) else LocalFrame(*origin)
        epoch = None if recording is None else recording.metadata.get("epoch_gpst")
        return read_rtklib_pos(p, frame, epoch_gpst=epoch, on_bad_line=on_bad_line)
    from .fixes_csv import read_fixes as read_fixes_csv

    return read_fixes_csv(p, origin, on_bad_line=on_bad_line)


# One module per format; importing a module registers its reader. Order = detection priority:
# the specific dataset formats first, the generic CSV (which any CSV with a time column resembles) last.
_MODULES = (
    "board_log",
    "rtklib",
    "ms_indoor",
    "furseal",
    "tagtools_nc",
    "broad",
    "gaitmap",
    "generic_csv",
)
for _m in _MODULES:
    importlib.import_module(f"{__name__}.{_m}")
