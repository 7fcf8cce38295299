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


def head_text(path: Path, n_bytes: int = 4096) -> str:
    """The first bytes of a file as text (for sniffing); empty if unreadable or binary."""
    try:
        with open(path, "rb") as f:
            data = f.read(n_bytes)
    except OSError:
        return ""
    if b"\x00" in data:
        return ""
    return data.decode("utf-8", errors="replace")


def detect_format(path: str | Path) -> str:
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
    return info.read(p, **options)


# One module per format; importing a module registers its reader. Order = detection priority.
_MODULES = (
    "board_log",
    "generic_csv",
    "rtklib",
    "ms_indoor",
    "furseal",
    "broad",
    "gaitmap",
)
for _m in _MODULES:
    importlib.import_module(f"{__name__}.{_m}")
