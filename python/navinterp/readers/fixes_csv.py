"""The generic fixes CSV (docs/formats.md): known positions at known times.

Local: `t[s],x[m],y[m],z[m]` (ENU metres) or geodetic: `t[s],lat[deg],lon[deg],h[m]`, converted to ENU
about `# origin: lat, lon, h` (or the `origin` option, or else the first fix). Optional `sigma[m]` or
`sigma_x,sigma_y,sigma_z`, `vx,vy,vz[m/s]`, `sigma_v` or `sigma_vx,sigma_vy,sigma_vz`; any other column
is kept in `Fixes.extra` (numbers, or text labels). An empty or NaN coordinate is an unknown axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BadLine, FormatError, MalformedLinesError, NavinterpError
from ..model import Fixes, LocalFrame
from ..units import UNITS, to_si
from . import check_on_bad_line
from .generic_csv import (
    TIME_NAMES,
    _csv_header,
    increasing_time_bad_lines,
    split_preamble,
)
from .text import parse_number, read_text

# column name -> (quantity, may be empty/NaN)
_KNOWN = {
    "x": ("length", True), "y": ("length", True), "z": ("length", True),
    "lat": ("angle", False), "lon": ("angle", False), "h": ("length", True),
    "sigma": ("length", True), "sigma_x": ("length", True), "sigma_y": ("length", True),
    "sigma_z": ("length", True),
    "vx": ("speed", True), "vy": ("speed", True), "vz": ("speed", True),
    "sigma_v": ("speed", True), "sigma_vx": ("speed", True), "sigma_vy": ("speed", True),
    "sigma_vz": ("speed", True),
}
# the smallest standard deviation taken seriously (m, m/s): below it the fits' weights 1/sigma^2 overflow
MIN_SIGMA = 1e-6
_RANGE_DEG = {"lat": 90.0, "lon": 180.0}


def _scale(unit: str, quantity: str) -> float:
    return UNITS[quantity][1][unit][0]

_SIGMA_COLUMNS = {"sigma", "sigma_x", "sigma_y", "sigma_z", "sigma_v", "sigma_vx", "sigma_vy", "sigma_vz"}


def _origin(path: Path, origin: Any, meta: dict[str, Any]) -> tuple[LocalFrame | None, str]:
    if origin is not None:
        if isinstance(origin, LocalFrame):
            return origin, "option"
        vals = [float(v) for v in origin]
        if len(vals) not in (2, 3):
            raise ValueError(f"origin must be (lat, lon) or (lat, lon, h), got {origin!r}")
        return LocalFrame(*vals), "option"
    if "origin" not in meta:
        return None, ""
    text = meta["origin"]
    parts = text if isinstance(text, list) else str(text).split(",")
    try:
        vals = [float(v) for v in parts]
    except (TypeError, ValueError):
        vals = []
    if len(vals) not in (2, 3) or not all(np.isfinite(vals)):
        raise FormatError(path, f"'# origin:' must be 'lat, lon, h' (degrees, degrees, metres), got {text!r}",
                          field="origin")
    try:
        return LocalFrame(*vals), "file"
    except NavinterpError as e:
        raise FormatError(path, f"'# origin:' {e}", field="origin") from None


def _columns(path: Path, header: Sequence[tuple[str, str | None]], line: int) -> tuple[dict[str, int], list[int]]:
    known: dict[str, int] = {}
    extra: list[int] = []
    for j, (name, unit) in enumerate(header):
        key = name.lower()
        if key in TIME_NAMES:
            key = "t"
        if key in known:
            raise FormatError(path, f"column {name!r} appears twice", line=line, field=name)
        if key == "t" or key in _KNOWN:
            quantity = "time" if key == "t" else _KNOWN[key][0]
            if not unit:
                raise FormatError(path, f"column {name!r} has no unit; write {name}[{UNITS[quantity][0]}] "
                                  f"(units of {quantity}: {', '.join(UNITS[quantity][1])})", line=line, field=name)
            if unit not in UNITS[quantity][1]:
                raise FormatError(path, f"unit {unit!r} is not a unit of {quantity} (accepted: "
                                  f"{', '.join(UNITS[quantity][1])})", line=line, field=name)
            known[key] = j
        else:
            extra.append(j)
    if "t" not in known:
        raise FormatError(path, "the header needs a time column t[s] (or time[...])", line=line)
    local, geo = [k for k in "xyz" if k in known], [k for k in ("lat", "lon") if k in known]
    if local and geo:
        raise FormatError(path, "give positions either as x,y,z or as lat,lon,h, not both", line=line)
    if not local and len(geo) != 2:
        raise FormatError(path, "the header needs position columns x[m],y[m](,z[m]) or lat[deg],lon[deg](,h[m])",
                          line=line)
    if local and not ("x" in known and "y" in known):
        raise FormatError(path, "local positions need at least x and y columns", line=line)
    if "h" in known and not geo:
        raise FormatError(path, "column h (height) belongs with lat/lon; local positions use z", line=line, field="h")
    for k, axes in (("sigma", ["sigma_x", "sigma_y", "sigma_z"]), ("sigma_v", ["sigma_vx", "sigma_vy", "sigma_vz"])):
        if k in known and any(a in known for a in axes):
            raise FormatError(path, f"give either {k} or {', '.join(axes)}, not both", line=line, field=k)
    if any(v in known for v in ("vx", "vy", "vz")) and not all(v in known for v in ("vx", "vy", "vz")):
        raise FormatError(path, "velocity needs all of vx, vy, vz (leave a field empty where unknown)", line=line)
    return known, extra


def read_fixes(path: str | Path, origin: LocalFrame | Sequence[float] | None = None, *,
               on_bad_line: str = "strict") -> Fixes:
    """Read a generic fixes CSV into `Fixes` (positions in metres, ENU; time in seconds on the
    recording's time base). Geodetic fixes are converted about `origin` ((lat, lon[, h]) degrees and
    metres, or a LocalFrame), else the file's `# origin:` line, else the first fix; the origin used is
    `Fixes.geodetic_origin`. `on_bad_line`: "strict" or "skip" (drop, reported in metadata["bad_lines"])."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    lines = read_text(path, "fixes text").splitlines()
    meta, h = split_preamble(path, lines)
    header = _csv_header(path, lines[h], h + 1)
    known, extra = _columns(path, header, h + 1)
    unit_of = {j: header[j][1] or "" for j in known.values()}  # the known columns' units (checked: given)
    names = [n for n, _ in header]
    ncol = len(names)
    allow_empty = {j: (key != "t" and _KNOWN[key][1]) for key, j in known.items()}
    rows, numbers, texts, bad = [], [], [], []
    for k, text in enumerate(lines[h + 1:]):
        line = h + 2 + k
        if not text.strip():
            bad.append(BadLine(line, "empty line"))
            continue
        parts = text.split(",")
        if len(parts) != ncol:
            bad.append(BadLine(line, f"{len(parts)} fields, expected {ncol}"))
            continue
        row, problem = [], None
        for key, j in known.items():
            s = parts[j].strip()
            if not s:
                if not allow_empty[j]:
                    problem = BadLine(line, "empty field", names[j])
                    break
                row.append(np.nan)
                continue
            try:
                v = parse_number(s)
            except ValueError:
                problem = BadLine(line, f'"{s}" is not a number', names[j])
                break
            if np.isinf(v) or (np.isnan(v) and not allow_empty[j]):
                problem = BadLine(line, f'"{s}" is not a finite number', names[j])
                break
            if key in _SIGMA_COLUMNS and np.isfinite(v) and not v * _scale(unit_of[j], _KNOWN[key][0]) >= MIN_SIGMA:
                problem = BadLine(line, f"standard deviation {s} {header[j][1]} must be at least {MIN_SIGMA:g} "
                                  f"{UNITS[_KNOWN[key][0]][0]}", names[j])
                break
            if key in _RANGE_DEG and not abs(v * _scale(unit_of[j], "angle")) <= _RANGE_DEG[key]:
                problem = BadLine(line, f"{s} {header[j][1]} is not a {'latitude' if key == 'lat' else 'longitude'} "
                                  f"(-{_RANGE_DEG[key]:g} .. {_RANGE_DEG[key]:g} deg)", names[j])
                break
            row.append(v)
        if problem is None:
            pos = [row[list(known).index(a)] for a in ("x", "y", "z", "lat") if a in known]
            vel = [row[list(known).index(a)] for a in ("vx", "vy", "vz") if a in known]
            if np.all(np.isnan(pos)) and np.all(np.isnan(vel)):
                problem = BadLine(line, "no coordinate or velocity is known at this fix")
        if problem is not None:
            bad.append(problem)
            continue
        rows.append(row)
        numbers.append(line)
        texts.append([parts[j].strip() for j in extra])
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(known))
    line_numbers = np.array(numbers, dtype=np.int64)
    col = {key: i for i, key in enumerate(known)}
    keep, back = increasing_time_bad_lines(data[:, col["t"]], line_numbers, names[known["t"]],
                                           unit_of[known["t"]])
    bad = sorted(bad + back, key=lambda b: b.line)
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use on_bad_line='skip' to drop and report them")
    data, line_numbers = data[keep], line_numbers[keep]
    texts = [r for r, k in zip(texts, keep, strict=True) if k]
    if not len(data):
        raise FormatError(path, "no valid fix lines")

    def si(key: str) -> np.ndarray:
        if key not in col:
            return np.full(len(data), np.nan)
        return to_si(data[:, col[key]], unit_of[known[key]], _KNOWN[key][0] if key != "t" else "time")

    t = si("t")
    frame, origin_source = _origin(path, origin, meta)
    if "lat" in col:
        lat, lon, hh = si("lat"), si("lon"), si("h")
        if frame is None:
            frame, origin_source = LocalFrame(float(lat[0]), float(lon[0]), float(hh[0]) if np.isfinite(hh[0])
                                              else 0.0), "first fix"
        unknown_h = ~np.isfinite(hh)
        # an unknown height is converted at the origin's height, then marked unknown (NaN up)
        position = frame.to_enu(lat, lon, np.where(unknown_h, frame.h0, hh))
        position[unknown_h, 2] = np.nan
    else:
        position = np.column_stack([si("x"), si("y"), si("z")])
    if "sigma" in col:
        sigma = np.repeat(si("sigma")[:, None], 3, axis=1)
    else:
        sigma = np.column_stack([si("sigma_x"), si("sigma_y"), si("sigma_z")])
    velocity = np.column_stack([si("vx"), si("vy"), si("vz")]) if "vx" in col else None
    if "sigma_v" in col:
        velocity_sigma = np.repeat(si("sigma_v")[:, None], 3, axis=1)
    elif "sigma_vx" in col:
        velocity_sigma = np.column_stack([si("sigma_vx"), si("sigma_vy"), si("sigma_vz")])
    else:
        velocity_sigma = None
    extras: dict[str, np.ndarray] = {}
    for i, j in enumerate(extra):
        vals = [r[i] for r in texts]
        try:
            extras[names[j]] = np.array([float(v) if v else np.nan for v in vals])
        except ValueError:
            extras[names[j]] = np.array(vals)  # labels: kept as text
    frame_name = str(meta.pop("frame", "ENU"))
    meta.pop("origin", None)
    meta.update({
        "source": str(path), "format": "generic-fixes-csv", "bad_lines": bad, "n_bad_lines": len(bad),
        "line_numbers": line_numbers,
        "extra_units": {names[j]: header[j][1] for j in extra if header[j][1]},
    })
    if origin_source:
        meta["origin_source"] = origin_source
    return Fixes(t=t, position=position, sigma=sigma, velocity=velocity, velocity_sigma=velocity_sigma,
                 geodetic_origin=frame, frame_name=frame_name, extra=extras, metadata=meta)
