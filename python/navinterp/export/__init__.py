"""Export: recordings and fixes in the generic formats (docs/formats.md), which the generic readers
read back exactly (floats written at round-trip precision, `repr`).

`write_recording(recording, path)` writes .csv or .parquet; `write_fixes(fixes, path)` the fixes CSV.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BadLine, NavinterpError
from ..model import Fixes, Recording
from ..readers.generic_csv import COLUMN_NAME, header_name

# metadata arrays longer than this are not written (listed in `omitted_metadata` instead): a header
# line of hundreds of thousands of line numbers helps nobody
MAX_METADATA_ARRAY = 1000

__all__ = ["write_fixes", "write_recording"]

# what the fixes reader adds itself; not written back as metadata
_FIXES_READER_KEYS = ("origin", "source", "format", "bad_lines", "n_bad_lines", "line_numbers", "extra_units",
                      "origin_source")


@dataclass
class _Column:
    header: str
    name: str
    unit: str
    values: np.ndarray


def _recording_columns(rec: Recording) -> list[_Column]:
    cols = [_Column("t[s]", "t", "s", rec.t)]
    for name, ch in rec.channels.items():
        base = COLUMN_NAME.get(name, name)
        data = ch.data.reshape(len(ch), -1)
        raw = None if ch.raw is None else np.asarray(ch.raw).reshape(len(ch), -1)
        names = [f"{base}_{a}" for a in ch.axes] if ch.axes else [base]
        for j, n in enumerate(names):
            cols.append(_Column(header_name(n, ch.unit), n, ch.unit, data[:, j]))
        if raw is not None:
            for j, n in enumerate(names):
                ru = ch.raw_unit or "count"
                cols.append(_Column(header_name(f"{n}_raw", ru), f"{n}_raw", ru, raw[:, j]))
    seen: set[str] = set()
    for c in cols:
        if c.name.lower() in seen:
            raise NavinterpError(f"two channels would both be written as column {c.name!r}")
        seen.add(c.name.lower())
    return cols


def _json_ready(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, BadLine):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, Path):
        return str(value)
    return value


def _metadata_lines(meta: dict[str, Any]) -> dict[str, str]:
    """Metadata as `key -> value text`: plain one-line strings as they are, everything else as JSON."""
    out: dict[str, str] = {}
    omitted = []
    for k, v in meta.items():
        if isinstance(v, np.ndarray) and v.size > MAX_METADATA_ARRAY:
            omitted.append(k)
            continue
        if isinstance(v, str) and "\n" not in v and v == v.strip():
            try:
                json.loads(v)
            except ValueError:
                out[str(k)] = v  # would not parse as JSON, so it reads back as this text
                continue
        try:
            out[str(k)] = json.dumps(_json_ready(v), ensure_ascii=False)
        except (TypeError, ValueError):
            out[str(k)] = json.dumps(repr(v))
    if omitted:
        out["omitted_metadata"] = json.dumps(omitted)
    return out


def _as_text(values: np.ndarray) -> list[str]:
    """repr is the shortest text that reads back as the same float64 (ints stay ints); NaN is empty."""
    if values.dtype.kind in "USO":
        return [str(v) for v in values.tolist()]
    return ["" if v != v else repr(v) for v in values.tolist()]


def write_recording(recording: Recording, path: str | Path) -> Path:
    """Write `recording` in the generic format: .csv (metadata as `# key: value` lines) or .parquet
    (units in the column names and field metadata, metadata in the schema). Returns the path."""
    path = Path(path)
    cols = _recording_columns(recording)
    # "columns" describes the units of the file the recording was read from, not of this one
    meta = _metadata_lines({k: v for k, v in recording.metadata.items() if k != "columns"})
    suffix = path.suffix.lower()
    if suffix == ".csv":
        _write_csv(path, meta, [c.header for c in cols], [c.values for c in cols])
    elif suffix in (".parquet", ".pq"):
        _write_parquet(path, meta, cols)
    else:
        raise NavinterpError(f"{path}: cannot tell the output format from {path.suffix!r}; use .csv or .parquet")
    return path


def _write_csv(path: Path, meta: dict[str, str], headers: list[str], columns: list[np.ndarray]) -> None:
    """`# key: value` lines, the header, then the rows: numbers at round-trip precision (shortest
    text that reads back as the same float64), NaN as an empty field. All-numeric tables are
    written by Arrow's CSV writer (a 10⁷-row path in seconds), others value by value."""
    from .atomic import atomic_write

    with atomic_write(path) as tmp:
        _write_csv_to(tmp, meta, headers, columns)


def _write_csv_to(path: Path, meta: dict[str, str], headers: list[str], columns: list[np.ndarray]) -> None:
    numeric = all(np.asarray(c).dtype.kind in "fiub" for c in columns)
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        for k, v in meta.items():
            f.write(f"# {k}: {v}\n")
        f.write(",".join(headers) + "\n")
        if not numeric:
            texts = [_as_text(c) for c in columns]
            for row in zip(*texts, strict=True):
                f.write(",".join(row) + "\n")
            return
    import pyarrow as pa
    import pyarrow.csv as pacsv

    def arrow(c) -> pa.Array:
        a = np.asarray(c)
        if a.dtype.kind == "b":
            return pa.array(a.astype(np.int64))
        # NaN is written as an empty field (a null); a mask rather than from_pandas=True, which
        # imports pandas (0.5 s) whenever it is installed
        return pa.array(a, mask=np.isnan(a)) if a.dtype.kind == "f" else pa.array(a)

    arrays = [arrow(c) for c in columns]
    table = pa.Table.from_arrays(arrays, names=[f"c{i}" for i in range(len(arrays))])
    with open(path, "ab") as out:
        pacsv.write_csv(table, out, pacsv.WriteOptions(include_header=False))


def _write_parquet(path: Path, meta: dict[str, str], cols: list[_Column]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields, arrays = [], []
    for c in cols:
        arr = pa.array(c.values)
        fields.append(pa.field(c.header, arr.type, metadata={"unit": c.unit}))
        arrays.append(arr)
    schema = pa.schema(fields, metadata={k: v for k, v in meta.items()})
    # float columns gain nothing from dictionary encoding, which costs 3x the write time
    from .atomic import atomic_write

    with atomic_write(path) as tmp:
        pq.write_table(pa.Table.from_arrays(arrays, schema=schema), tmp, use_dictionary=False)


def write_fixes(fixes: Fixes, path: str | Path) -> Path:
    """Write fixes as the generic fixes CSV: ENU metres (with `# origin: lat, lon, h` when they came
    from geodetic coordinates), per-axis sigma and velocity where known, extra columns by name."""
    path = Path(path)
    headers = ["t[s]", "x[m]", "y[m]", "z[m]"]
    columns = [fixes.t, *fixes.position.T]
    if np.isfinite(fixes.sigma).any():
        headers += ["sigma_x[m]", "sigma_y[m]", "sigma_z[m]"]
        columns += list(fixes.sigma.T)
    if fixes.velocity is not None:
        headers += ["vx[m/s]", "vy[m/s]", "vz[m/s]"]
        columns += list(fixes.velocity.T)
    if fixes.velocity_sigma is not None:
        headers += ["sigma_vx[m/s]", "sigma_vy[m/s]", "sigma_vz[m/s]"]
        columns += list(fixes.velocity_sigma.T)
    for k, v in fixes.extra.items():
        if any(ch in str(k) for ch in ",[]\n"):
            raise NavinterpError(f"fix column name {k!r} cannot be written in a CSV header")
        headers.append(header_name(str(k), fixes.metadata.get("extra_units", {}).get(k)))
        columns.append(np.asarray(v))
    meta = dict(fixes.metadata)
    meta["frame"] = fixes.frame_name
    lines = _metadata_lines({k: v for k, v in meta.items() if k not in _FIXES_READER_KEYS})
    if fixes.geodetic_origin is not None:
        o = fixes.geodetic_origin
        lines = {"origin": f"{o.lat0!r}, {o.lon0!r}, {o.h0!r}", **lines}
    for c in columns:
        if c.dtype.kind in "US" and any("," in s or "\n" in s for s in c.astype(str)):
            raise NavinterpError("fix labels with commas or line breaks cannot be written to CSV")
    _write_csv(path, lines, headers, columns)
    return path


# Exports of a Solution (path with uncertainty, residuals, calibration, geodetic files).
from .calibration import read_calibration, write_calibration  # noqa: E402
from .geo import write_geojson, write_gpx  # noqa: E402
from .path import read_path, read_residuals, write_path, write_residuals  # noqa: E402
from .results import read_solution, write_solution, write_solution_files  # noqa: E402

__all__ += ["read_calibration", "read_path", "read_residuals", "read_solution", "write_calibration",
            "write_geojson", "write_gpx", "write_path", "write_residuals", "write_solution", "write_solution_files"]
