"""The path of a Solution with its uncertainty (CSV or Parquet), and the residuals at the fixes (CSV).

Path columns (in the fixes' frame, ENU unless the solution says otherwise):
`t[s],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],sigma_x[m],sigma_y[m],sigma_z[m]`, then
`qw[1],qx[1],qy[1],qz[1]` (attitude quaternion body → navigation frame) when the method has one,
`extrapolated` (1 after the last fix, else 0) and `magnetic_disturbance` (1/0) when the solution
flags it. NaN (empty in CSV) marks a state the method did not estimate. Method, frame and units are
`# key: value` lines of the CSV and schema metadata of the Parquet file. Floats are written at
round-trip precision: `read_path` gives back the identical float64 arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..errors import NavinterpError
from ..estimate.solution import Solution
from ..model import Fixes, LocalFrame
from . import _Column, _write_csv
from .atomic import atomic_write

AXES = ("x", "y", "z")
FRAME_AXES = {"ENU": "x east, y north, z up"}
UNITS_NOTE = ("t s; x, y, z m; vx, vy, vz m/s; sigma_* m (one standard deviation); qw, qx, qy, qz 1 "
              "(quaternion body -> navigation frame); extrapolated 1 = after the last fix")


@dataclass
class PathTable:
    """What a path file holds, as read back by `read_path`."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray | None
    position_sigma: np.ndarray
    attitude: np.ndarray | None
    extrapolated: np.ndarray
    magnetic_disturbance: np.ndarray | None
    metadata: dict[str, Any] = field(default_factory=dict)


def plan_axis_labels(frame_name: str) -> tuple[str, str]:
    """Plan-view axis titles: east/north only when the frame is ENU."""
    if frame_name.upper() == "ENU":
        return "x (east) [m]", "y (north) [m]"
    return "x [m]", "y [m]"


def frame_description(frame_name: str) -> str:
    """The frame's name with its axes where known, e.g. "ENU (x east, y north, z up)"."""
    axes = FRAME_AXES.get(frame_name)
    return f"{frame_name} ({axes})" if axes else frame_name


def _path_columns(sol: Solution) -> list[_Column]:
    n = len(sol.t)
    cols = [_Column("t[s]", "t", "s", np.asarray(sol.t, dtype=np.float64))]
    # one transposing copy per array, so that every column is contiguous (Arrow then takes it
    # without a strided copy: a 37-hour path has 10⁷ rows)
    pos = np.ascontiguousarray(sol.position.T)
    cols += [_Column(f"{a}[m]", a, "m", pos[j]) for j, a in enumerate(AXES)]
    vel = np.ascontiguousarray(sol.velocity.T) if sol.velocity is not None else np.full((3, n), np.nan)
    cols += [_Column(f"v{a}[m/s]", f"v{a}", "m/s", vel[j]) for j, a in enumerate(AXES)]
    sig = np.ascontiguousarray(sol.position_sigma.T)
    cols += [_Column(f"sigma_{a}[m]", f"sigma_{a}", "m", sig[j]) for j, a in enumerate(AXES)]
    if sol.attitude is not None:
        att = np.ascontiguousarray(sol.attitude.T)
        cols += [_Column(f"q{c}[1]", f"q{c}", "1", att[j]) for j, c in enumerate("wxyz")]
    cols.append(_Column("extrapolated", "extrapolated", "", sol.extrapolated.astype(np.uint8)))
    mag = magnetic_disturbance(sol)
    if mag is not None:
        cols.append(_Column("magnetic_disturbance", "magnetic_disturbance", "", mag.astype(np.uint8)))
    for c in cols:
        if len(c.values) != n:
            raise NavinterpError(f"solution column {c.name!r} has {len(c.values)} values for {n} samples")
    return cols


def magnetic_disturbance(sol: Solution) -> np.ndarray | None:
    """The solution's per-sample magnetic-disturbance mask (`metadata["magnetic_disturbance"]`), or None."""
    m = sol.metadata.get("magnetic_disturbance")
    if m is None:
        return None
    m = np.asarray(m, dtype=bool)
    if m.shape != (len(sol.t),):
        raise NavinterpError(f"metadata['magnetic_disturbance'] must be a mask of {len(sol.t)} samples, "
                             f"got shape {m.shape}")
    return m


def path_metadata(sol: Solution, origin: LocalFrame | None = None) -> dict[str, str]:
    """The `# key: value` lines of a path file: method, frame and its axes, units, the geodetic
    origin (degrees, m) where known."""
    meta = {
        "content": "navinterp path",
        "method": sol.method,
        "frame": sol.frame_name,
        "frame_axes": FRAME_AXES.get(sol.frame_name, "as the fixes' frame"),
        "units": UNITS_NOTE,
        "last_fix_time_s": repr(sol.last_fix_time),
        "navinterp_version": __version__,
    }
    origin = origin or sol.fixes.geodetic_origin
    if origin is not None:
        meta["origin"] = f"{origin.lat0!r}, {origin.lon0!r}, {origin.h0!r}"
        meta["origin_units"] = "latitude degrees, longitude degrees, height m (WGS-84)"
    return meta


def write_path(solution: Solution, path: str | Path, origin: LocalFrame | None = None) -> Path:
    """Write the path of `solution` to .csv or .parquet (see the module text). Returns the path."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    cols = _path_columns(solution)
    meta = path_metadata(solution, origin)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        _write_csv(path, meta, [c.header for c in cols], [c.values for c in cols])
    elif suffix in (".parquet", ".pq"):
        fields, arrays = [], []
        for c in cols:
            arr = pa.array(c.values.astype(bool) if c.unit == "" else c.values)
            fields.append(pa.field(c.header, arr.type, metadata={"unit": c.unit} if c.unit else None))
            arrays.append(arr)
        schema = pa.schema(fields, metadata=meta)
        # float columns gain nothing from dictionary encoding, which costs 3x the write time
        with atomic_write(path) as tmp:
            pq.write_table(pa.Table.from_arrays(arrays, schema=schema), tmp, use_dictionary=False)
    else:
        raise NavinterpError(f"{path}: cannot tell the output format from {path.suffix!r}; use .csv or .parquet")
    return path


def _read_arrow(path: Path):
    """The Arrow table and the metadata of a CSV or Parquet file written here."""
    if path.suffix.lower() in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    else:
        import pyarrow.csv as pcsv

        meta, skip = {}, 0
        with open(path, encoding="utf-8") as f:
            for line in f:
                if not line.startswith("#"):
                    break
                key, _, value = line[1:].strip().partition(":")
                meta[key.strip()] = value.strip()
                skip += 1
        table = pcsv.read_csv(path, read_options=pcsv.ReadOptions(skip_rows=skip),
                              convert_options=pcsv.ConvertOptions(strings_can_be_null=True))
    return table, meta


def _read_table(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Columns by header and the `# key: value` metadata of a CSV or Parquet file written here."""
    import pyarrow as pa

    try:
        table, meta = _read_arrow(path)
        cols = {}
        for name, col in zip(table.column_names, table.columns, strict=True):
            if pa.types.is_integer(col.type) or pa.types.is_boolean(col.type):
                cols[name] = col.to_numpy(zero_copy_only=False)
            else:
                cols[name] = col.cast(pa.float64()).fill_null(np.nan).to_numpy(zero_copy_only=False).astype(
                    np.float64)
    except (pa.ArrowException, OSError, UnicodeDecodeError) as e:
        reason = getattr(e, "strerror", None) or str(e).splitlines()[0]
        raise NavinterpError(f"{path}: not a readable navinterp table ({reason})") from None
    return cols, meta


def read_path(path: str | Path) -> PathTable:
    """Read a path file written by `write_path` (identical float64 values)."""
    path = Path(path)
    cols, meta = _read_table(path)
    missing = [h for h in ("t[s]", "x[m]", "y[m]", "z[m]") if h not in cols]
    if missing:
        raise NavinterpError(f"{path}: not a navinterp path file, it lacks the columns {', '.join(missing)}")
    if len(cols["t[s]"]) == 0:
        raise NavinterpError(f"{path}: a path file without rows (header only): cut short or empty")

    def stack(headers: list[str]) -> np.ndarray | None:
        if not all(h in cols for h in headers):
            return None
        return np.column_stack([np.asarray(cols[h], dtype=np.float64) for h in headers])

    vel = stack([f"v{a}[m/s]" for a in AXES])
    if vel is not None and np.isnan(vel).all():
        vel = None
    sig = stack([f"sigma_{a}[m]" for a in AXES])
    mag = cols.get("magnetic_disturbance")
    position = stack([f"{a}[m]" for a in AXES])
    assert position is not None  # required columns, checked above
    return PathTable(
        t=np.asarray(cols["t[s]"], dtype=np.float64),
        position=position,
        velocity=vel,
        position_sigma=sig if sig is not None else np.full((len(cols["t[s]"]), 3), np.nan),
        attitude=stack([f"q{c}[1]" for c in "wxyz"]),
        extrapolated=np.asarray(cols.get("extrapolated", np.zeros(len(cols["t[s]"]))), dtype=bool),
        magnetic_disturbance=None if mag is None else np.asarray(mag, dtype=bool),
        metadata=meta,
    )


# --- residuals at the fixes -----------------------------------------------------------------------

def write_residuals(solution: Solution, path: str | Path, origin: LocalFrame | None = None) -> Path:
    """Write the fixes and the residual at each (fix − path, m) as CSV:
    `t[s],fix_x[m],…,fix_sigma_x[m],…,path_x[m],…,residual_x[m],…,normalized_x[1],…`, where
    normalized = residual / fix sigma. Reads back with `read_residuals` into the fixes and residuals."""
    path = Path(path)
    f = solution.fixes
    at = solution.position_at(f.t)
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = solution.residuals / f.sigma
    headers = ["t[s]"]
    columns = [f.t]
    for prefix, unit, arr in (("fix", "m", f.position), ("fix_sigma", "m", f.sigma), ("path", "m", at),
                              ("residual", "m", solution.residuals), ("normalized", "1", norm)):
        headers += [f"{prefix}_{a}[{unit}]" for a in AXES]
        columns += [arr[:, j] for j in range(3)]
    meta = {
        "content": "navinterp residuals at the fixes",
        "method": solution.method,
        "frame": f.frame_name,
        "frame_axes": FRAME_AXES.get(f.frame_name, "as the fixes' frame"),
        "units": "t s; fix_*, fix_sigma_*, path_*, residual_* m; residual = fix - path; normalized = "
                 "residual / fix_sigma (1); empty = axis not given by the fix",
        "residual_rms_m": repr(solution.residual_rms()),
    }
    origin = origin or f.geodetic_origin
    if origin is not None:
        meta["origin"] = f"{origin.lat0!r}, {origin.lon0!r}, {origin.h0!r}"
    _write_csv(path, meta, headers, columns)
    return path


def read_residuals(path: str | Path) -> tuple[Fixes, np.ndarray, dict[str, str]]:
    """(fixes, residuals (n, 3) m, metadata) from a file written by `write_residuals`."""
    path = Path(path)
    cols, meta = _read_table(path)
    if "t[s]" not in cols or "residual_x[m]" not in cols:
        raise NavinterpError(f"{path}: not a navinterp residuals file (needs t[s] and residual_x[m] columns)")

    def stack(prefix):
        return np.column_stack([np.asarray(cols[f"{prefix}_{a}[m]"], dtype=np.float64) for a in AXES])

    origin = parse_origin(meta.get("origin"))
    fixes = Fixes(t=np.asarray(cols["t[s]"], dtype=np.float64), position=stack("fix"), sigma=stack("fix_sigma"),
                  geodetic_origin=origin, frame_name=meta.get("frame", "ENU"))
    return fixes, stack("residual"), meta


def parse_origin(text: str | None) -> LocalFrame | None:
    """A `lat, lon, h` metadata value (degrees, degrees, m) as a LocalFrame; None when empty."""
    if not text:
        return None
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise NavinterpError(f"origin {text!r} is not 'lat, lon, h'") from None
    if len(vals) not in (2, 3):
        raise NavinterpError(f"origin {text!r} is not 'lat, lon, h'")
    return LocalFrame(*vals)

