"""The calibration file: a board description TOML (see boards/thesis.toml) extended by a
`[<sensor>.calibration]` table per calibrated sensor holding every coefficient with its standard
error (`<name>_stderr`) and the recordings it came from. Where the board model can use a result
directly (zero_counts, temperature_coefficient), that key is updated too.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from ..board import BoardDescription
from ..errors import FormatError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _plain(v: Any) -> Any:
    """numpy values -> TOML-writable floats and lists (NaN is kept: TOML has nan)."""
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return float(v)
    if isinstance(v, (np.integer, int)) and not isinstance(v, bool):
        return int(v)
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def load_document(board: str | Path | None) -> dict[str, Any]:
    """The board description as a TOML document (default: the thesis board)."""
    if board is None:
        text = (resources.files("navinterp") / "boards" / "thesis.toml").read_text(encoding="utf-8")
    else:
        from ..readers.text import read_text

        text = read_text(board, "board description")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise FormatError(board if board is not None else "thesis.toml", f"not valid TOML: {e}") from None


def update(doc: dict[str, Any], sensor: str, calibration: dict[str, Any],
           keys: dict[str, Any] | None = None) -> dict[str, Any]:
    """Store `calibration` under [sensor.calibration] and set the sensor's own `keys`."""
    table = doc.setdefault(sensor, {})
    table.update(_plain(keys or {}))
    table["calibration"] = _plain(calibration)
    return doc


def write(doc: dict[str, Any], path: str | Path) -> None:
    """Write the document and check that it still reads as a board description."""
    p = Path(path)
    text = tomli_w.dumps(doc)
    BoardDescription.from_toml_text(text, str(p))
    from ..export.atomic import write_text

    write_text(p, text)


def read_calibration(path: str | Path) -> dict[str, dict[str, Any]]:
    """The calibration tables of a board file, by sensor name."""
    doc = load_document(path)
    return {k: v["calibration"] for k, v in doc.items() if isinstance(v, dict) and "calibration" in v}


def axes_table(v: np.ndarray) -> dict[str, float]:
    return {a: float(x) for a, x in zip("xyz", np.asarray(v).ravel(), strict=True)}
