"""Text input shared by the readers: UTF-8 with or without a byte-order mark (the mark is dropped),
anything else a FormatError naming the file and the byte; numbers as documented (Python's `float`
would also take `1_0` as 10, which no logger writes)."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError

BOM = "\ufeff"


def read_text(path: str | Path, what: str = "text") -> str:
    """The file's text (UTF-8, a leading BOM removed); a FormatError if it is unreadable or not UTF-8."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise FormatError(path, f"cannot read {what}: {e.strerror}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise FormatError(path, f"not UTF-8 {what} (byte 0x{data[e.start]:02x} at offset {e.start}); save it as "
                          "UTF-8") from None


def parse_number(text: str) -> float:
    """`float(text)`, but refusing digit-group underscores (`1_0`): ValueError."""
    if "_" in text:
        raise ValueError(f"{text!r} is not a number")
    return float(text)
