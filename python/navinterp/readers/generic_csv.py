"""The generic recording format (docs/formats.md): a CSV (or Parquet) table with a header of column
names carrying their units in brackets, e.g. `t[s],acc_x[m/s^2],...,gyr_z[rad/s],mag_x[uT],...,temp[degC]`.

Column roles come from the names: `t`/`time` is the time base; `acc`, `gyr`/`gyro`, `mag` with
`_x,_y,_z` are the body-frame vector sensors; `temp`, `depth`, `pressure`, `speed` are scalars;
`<column>_raw` holds the raw counts of `<column>`; anything else is kept as an extra channel.
A unit is never guessed: a sensor column without one is an error naming the column.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BadLine, FormatError, MalformedLinesError
from ..model import Channel, Dataset, Recording
from ..units import RAW_UNITS, UNITS, to_si
from . import check_on_bad_line, head_text, register
from .text import parse_number, read_text

TIME_NAMES = ("t", "time")
VECTOR_PREFIXES = {"acc": "accelerometer", "gyr": "gyroscope", "gyro": "gyroscope", "mag": "magnetometer"}
SCALAR_NAMES = {"temp": "temperature", "depth": "depth", "pressure": "pressure", "speed": "speed"}
QUANTITY = {"accelerometer": "acceleration", "gyroscope": "angular_rate", "magnetometer": "magnetic_field",
            "temperature": "temperature", "depth": "length", "pressure": "pressure", "speed": "speed"}
# channel name -> column name (prefix) used when writing; the reader accepts VECTOR_PREFIXES too
COLUMN_NAME = {"accelerometer": "acc", "gyroscope": "gyr", "magnetometer": "mag", "temperature": "temp",
               "depth": "depth", "pressure": "pressure", "speed": "speed"}
# metadata keys the reader sets itself; the file's own values of them are kept as "original_<key>"
RESERVED_METADATA = ("format", "source", "bad_lines", "n_bad_lines")

_HEADER_NAME = re.compile(r"^\s*([^\[\]]*?)\s*(?:\[([^\[\]]*)\])?\s*$")
_VECTOR = re.compile(r"^(acc|gyr|gyro|mag)_([xyz])$", re.IGNORECASE)
# spellings of units that people write; mapped to the names in units.UNITS
_UNIT_ALIASES = {"µT": "uT", "μT": "uT", "m/s²": "m/s^2", "°C": "degC", "°/s": "deg/s", "counts": "count"}


def parse_header_name(text: str) -> tuple[str, str | None]:
    """`acc_x[m/s^2]` -> ("acc_x", "m/s^2"); `label` -> ("label", None)."""
    m = _HEADER_NAME.match(text)
    if not m or not m.group(1):
        raise ValueError(f"column name {text!r} is not `name` or `name[unit]`")
    unit = m.group(2)
    if unit is not None:
        unit = unit.strip()
        unit = _UNIT_ALIASES.get(unit, unit) or None
    return m.group(1), unit


def header_name(name: str, unit: str | None) -> str:
    return f"{name}[{unit}]" if unit else name


def parse_metadata_value(text: str) -> Any:
    """`# key: value` values: JSON where they parse as JSON (numbers, lists, quoted strings), else text."""
    text = text.strip()
    try:
        return json.loads(text)
    except ValueError:
        return text


@dataclass
class TextTable:
    """Numeric rows of a text table that survived parsing, with their 1-based line numbers."""

    data: np.ndarray  # (rows, columns) float64, NaN where a field was empty
    line_numbers: np.ndarray
    bad_lines: list[BadLine] = field(default_factory=list)


def parse_numeric_lines(lines: Sequence[str], first_line: int, names: Sequence[str],
                        required: Sequence[str] = ()) -> TextTable:
    """Parse comma-separated numeric lines; `lines[0]` is line `first_line` of the file.

    A line is bad (reported, not kept) if it is empty, has the wrong number of fields, a field that is
    not a number, or an empty or non-finite field in a `required` column. Empty optional fields are NaN.
    """
    ncol = len(names)
    req = [names.index(r) for r in required]
    rows: list[list[float]] = []
    numbers: list[int] = []
    bad: list[BadLine] = []
    for k, text in enumerate(lines):
        line = first_line + k
        if not text.strip():
            bad.append(BadLine(line, "empty line"))
            continue
        parts = text.split(",")
        if len(parts) != ncol:
            bad.append(BadLine(line, f"{len(parts)} fields, expected {ncol}"))
            continue
        try:
            if "_" in text:
                raise ValueError  # `1_0` is not a number: the field-by-field parse below names it
            row = [float(p) for p in parts]
        except ValueError:
            row, problem = [], None
            for j, p in enumerate(parts):
                s = p.strip()
                if not s:
                    row.append(np.nan)
                    continue
                try:
                    row.append(parse_number(s))
                except ValueError:
                    problem = BadLine(line, f'"{s}" is not a number', names[j])
                    break
            if problem is not None:
                bad.append(problem)
                continue
            empty = next((j for j in req if not parts[j].strip()), None)
            if empty is not None:
                bad.append(BadLine(line, "empty field in a required column", names[empty]))
                continue
        rows.append(row)
        numbers.append(line)
    data = np.array(rows, dtype=np.float64).reshape(len(rows), ncol)
    line_numbers = np.array(numbers, dtype=np.int64)
    if req and len(data):
        finite = np.isfinite(data[:, req])
        rows_bad = np.flatnonzero(~finite.all(axis=1))
        for i in rows_bad:
            j = req[int(np.argmin(finite[i]))]
            bad.append(BadLine(int(line_numbers[i]),
                               f'value "{float(data[i, j])!r}" is not finite in a required column', names[j]))
        keep = finite.all(axis=1)
        data, line_numbers = data[keep], line_numbers[keep]
    bad.sort(key=lambda b: b.line)
    return TextTable(data, line_numbers, bad)


def increasing_time_bad_lines(t: np.ndarray, line_numbers: np.ndarray, time_name: str, unit: str
                              ) -> tuple[np.ndarray, list[BadLine]]:
    """Rows whose time is not after every earlier row's (duplicates, steps back), as bad lines;
    returns the mask of rows to keep. Dropping them leaves a strictly increasing time."""
    if len(t) < 2:
        return np.ones(len(t), bool), []
    prev_max = np.maximum.accumulate(t)[:-1]
    keep = np.concatenate([[True], t[1:] > prev_max])
    kept = np.flatnonzero(keep)
    bad = []
    for i in np.flatnonzero(~keep):
        p = kept[np.searchsorted(kept, i) - 1]  # the last kept row before i holds the running maximum
        what = "duplicate time" if t[i] == t[p] else "time goes back:"
        bad.append(BadLine(int(line_numbers[i]), f"{what} {float(t[i])!r} {unit} after {float(t[p])!r} {unit} on line "
                                                  f"{int(line_numbers[p])}", time_name))
    return keep, bad


@dataclass
class _ChannelPlan:
    name: str
    columns: list[int]
    axes: tuple[str, ...]
    unit: str
    quantity: str | None  # None: an extra channel, kept in its own unit
    raw_columns: list[int] | None = None
    raw_unit: str | None = None


@dataclass
class _Plan:
    names: list[str]
    time_column: int
    time_unit: str
    channels: list[_ChannelPlan]

    @property
    def required(self) -> list[str]:
        cols = [self.time_column] + [c for ch in self.channels if ch.axes and ch.quantity for c in ch.columns]
        return [self.names[c] for c in cols]


def _plan(path: Path, header: Sequence[tuple[str, str | None]], units: Mapping[str, str] | None) -> _Plan:
    """Decide each column's role and unit from the header (and the `units` option)."""
    units = dict(units or {})
    names = [n for n, _ in header]
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise FormatError(path, f"column {n!r} appears twice in the header", line=None, field=n)
        seen.add(n)
    lower = [n.lower() for n in names]
    times = [i for i, n in enumerate(lower) if n in TIME_NAMES]
    if len(times) != 1:
        raise FormatError(path, "the header needs exactly one time column, `t` or `time` (with its unit, "
                          f"e.g. t[s]); columns are {', '.join(names)}")
    tc = times[0]
    t_unit = _unit_for(path, names[tc], header[tc][1], [names[tc], "t", "time"], units, "time")

    raw_of: dict[str, int] = {}
    vectors: dict[str, dict[str, int]] = {}
    vector_keys: dict[str, str] = {}
    scalars: list[tuple[str, int]] = []
    extras: list[int] = []
    for i, n in enumerate(names):
        if i == tc:
            continue
        if lower[i].endswith("_raw"):
            raw_of[n[:-4]] = i
            continue
        m = _VECTOR.match(n)
        if m:
            prefix, axis = m.group(1).lower(), m.group(2).lower()
            ch = VECTOR_PREFIXES[prefix]
            if vector_keys.setdefault(ch, prefix) != prefix:
                raise FormatError(path, f"the {ch} is given both as {vector_keys[ch]}_* and {prefix}_* columns",
                                  field=n)
            vectors.setdefault(ch, {})[axis] = i
        elif lower[i] in SCALAR_NAMES:
            scalars.append((SCALAR_NAMES[lower[i]], i))
        else:
            extras.append(i)

    plans: list[_ChannelPlan] = []
    for ch, cols in vectors.items():
        prefix = vector_keys[ch]
        missing = [f"{prefix}_{a}" for a in "xyz" if a not in cols]
        if missing:
            raise FormatError(path, f"the {ch} needs all three axes {prefix}_x, {prefix}_y, {prefix}_z; "
                              f"missing {', '.join(missing)}", field=missing[0])
        idx = [cols[a] for a in "xyz"]
        unit = _channel_unit(path, ch, prefix, [(names[i], header[i][1]) for i in idx], units)
        plans.append(_ChannelPlan(ch, idx, ("x", "y", "z"), unit, QUANTITY[ch]))
    for ch, i in scalars:
        unit = _channel_unit(path, ch, names[i], [(names[i], header[i][1])], units)
        plans.append(_ChannelPlan(ch, [i], (), unit, QUANTITY[ch]))
    plans.extend(_extra_plans(names, header, extras, units))

    by_column = {names[c]: p for p in plans for c in p.columns}
    for base, ri in raw_of.items():
        if base not in by_column:
            raise FormatError(path, f"raw column {names[ri]!r} has no column {base!r} beside it", field=names[ri])
    for p in plans:
        col_names = [names[c] for c in p.columns]
        maybe = [raw_of.get(c) for c in col_names]
        if all(g is None for g in maybe):
            continue
        if any(g is None for g in maybe):
            lack = [f"{c}_raw" for c, g in zip(col_names, maybe, strict=True) if g is None]
            raise FormatError(path, f"raw columns of {p.name} are incomplete: missing {', '.join(lack)}", field=lack[0])
        got = [g for g in maybe if g is not None]
        raw_units = {header[g][1] for g in got}
        if len(raw_units) != 1:
            raise FormatError(path, f"raw columns of {p.name} have different units {sorted(map(str, raw_units))}",
                              field=names[got[0]])
        p.raw_columns, p.raw_unit = got, raw_units.pop() or "count"
    return _Plan(names, tc, t_unit, sorted(plans, key=lambda p: p.columns[0]))


def _unit_for(path: Path, column: str, declared: str | None, keys: Sequence[str], units: Mapping[str, str],
              quantity: str | None) -> str:
    given = next((units[k] for k in keys if k in units), None)
    if declared and given and declared != given:
        raise FormatError(path, f"column {column!r} declares unit {declared!r} in the header but {given!r} "
                          "was passed as an option", field=column)
    unit = declared or given
    if not unit:
        hint = f"write {column}[unit] in the header or pass units={{{keys[-1]!r}: ...}}"
        if quantity:
            hint += f" (units of {quantity}: {', '.join(list(UNITS[quantity][1]) + list(RAW_UNITS))})"
        raise FormatError(path, f"column {column!r} has no unit; {hint}", field=column)
    if quantity == "time" and unit in RAW_UNITS:
        raise FormatError(path, f"column {column!r} has unit {unit!r}: time must be in "
                          f"{', '.join(UNITS['time'][1])} (sample counters are not a time base; give the rate "
                          "instead, or convert the column)", field=column)
    if quantity:
        try:
            to_si(np.empty(0), unit, quantity)
        except ValueError as e:
            raise FormatError(path, str(e), field=column) from None
    return unit


def _channel_unit(path: Path, channel: str, prefix: str, cols: list[tuple[str, str | None]],
                  units: Mapping[str, str]) -> str:
    got = [_unit_for(path, c, u, [c, channel, prefix], units, QUANTITY[channel]) for c, u in cols]
    if len(set(got)) != 1:
        raise FormatError(path, f"the {channel} axes have different units {got}", field=cols[0][0])
    return got[0]


def _extra_plans(names, header, extras: list[int], units: Mapping[str, str]) -> list[_ChannelPlan]:
    """Extra columns `<base>_<axis>` sharing base and unit (two or more, base not itself a column)
    form one vector channel `<base>`; every other extra column is its own channel. Units as declared."""
    unit_of = {i: header[i][1] or units.get(names[i]) or "" for i in extras}
    groups: dict[tuple[str, str], list[int]] = {}
    for i in extras:
        base, sep, _ = names[i].rpartition("_")
        if sep and base and base not in names:
            groups.setdefault((base, unit_of[i]), []).append(i)
    grouped = {i: key for key, cols in groups.items() if len(cols) >= 2 for i in cols}
    plans, done = [], set()
    for i in extras:
        if i in grouped:
            key = grouped[i]
            if key in done:
                continue
            done.add(key)
            cols = groups[key]
            axes = tuple(names[c].rpartition("_")[2] for c in cols)
            plans.append(_ChannelPlan(key[0], cols, axes, key[1], None))
        else:
            plans.append(_ChannelPlan(names[i], [i], (), unit_of[i], None))
    return plans


def _raw_values(values: np.ndarray, unit: str) -> np.ndarray:
    """Raw counts as integers when they are whole numbers (ADC counts), else as read."""
    if unit == "count" and np.all(np.isfinite(values)) and np.all(values == np.round(values)) \
            and np.all(np.abs(values) < 2**53):
        return values.astype(np.int64)
    return values


def build_recording(path: Path, plan: _Plan, data: np.ndarray, line_numbers: np.ndarray, bad: list[BadLine],
                    metadata: dict[str, Any], on_bad_line: str, fmt: str, row_word: str = "line") -> Dataset:
    """Check time, apply the strict/skip policy, convert to SI and assemble the Recording."""
    tname = plan.names[plan.time_column]
    keep, back = increasing_time_bad_lines(data[:, plan.time_column], line_numbers, tname, plan.time_unit)
    bad = sorted(bad + back, key=lambda b: b.line)
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use skip mode (on_bad_line='skip', --skip-bad-lines) "
                                  "to drop and report them")
    data, line_numbers = data[keep], line_numbers[keep]
    if not len(data):
        raise FormatError(path, f"no valid data {row_word}s")
    t = to_si(data[:, plan.time_column], plan.time_unit, "time")
    channels: dict[str, Channel] = {}
    for p in plan.channels:
        cols = p.columns if p.axes else p.columns[0]
        values = data[:, cols]
        unit = p.unit
        if p.quantity is not None:
            values = to_si(values, p.unit, p.quantity)
            unit = p.unit if p.unit in RAW_UNITS else UNITS[p.quantity][0]
        raw = None
        if p.raw_columns is not None:
            raw = _raw_values(data[:, p.raw_columns if p.axes else p.raw_columns[0]], p.raw_unit or "count")
        channels[p.name] = Channel(p.name, values, unit, p.axes, raw=raw, raw_unit=p.raw_unit)
    meta: dict[str, Any] = {}
    for k, v in metadata.items():
        meta[f"original_{k}" if k in RESERVED_METADATA else k] = v
    meta.update({
        "source": str(path), "format": fmt,
        "columns": {plan.names[plan.time_column]: plan.time_unit,
                    **{plan.names[c]: p.unit for p in plan.channels for c in p.columns}},
        "bad_lines": bad, "n_bad_lines": len(bad),
        f"{row_word}_numbers": line_numbers,
    })
    notes = [str(b) for b in bad[:10]] + ([f"... {len(bad) - 10} more malformed {row_word}s"] if len(bad) > 10 else [])
    return Dataset(recording=Recording(t, channels, meta), notes=notes)


# ---------------------------------------------------------------- CSV


def split_preamble(path: Path, lines: Sequence[str]) -> tuple[dict[str, Any], int]:
    """Leading `# key: value` lines -> metadata; returns it and the index of the header line.
    `#` lines without a colon are kept in metadata["comments"]."""
    meta: dict[str, Any] = {}
    comments: list[str] = []
    for i, text in enumerate(lines):
        s = text.strip()
        if not s:
            continue
        if not s.startswith("#"):
            if comments:
                meta["comments"] = comments
            return meta, i
        body = s[1:].strip()
        key, sep, value = body.partition(":")
        if sep and key.strip() and " " not in key.strip():
            meta[key.strip()] = parse_metadata_value(value)
        elif body:
            comments.append(body)
    raise FormatError(path, "no header line (column names) found")


def _csv_header(path: Path, text: str, line: int) -> list[tuple[str, str | None]]:
    out = []
    for j, cell in enumerate(text.split(",")):
        try:
            out.append(parse_header_name(cell))
        except ValueError as e:
            raise FormatError(path, str(e), line=line, field=str(j + 1)) from None
    return out


def _looks_like_recording(names: Sequence[str]) -> bool:
    low = [n.lower() for n in names]
    return any(n in TIME_NAMES for n in low) and any(_VECTOR.match(n) or n in SCALAR_NAMES for n in low)


def _sniff_csv(path: Path) -> bool:
    text = head_text(path)
    if not text:
        return False
    for line in text.splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        try:
            names = [parse_header_name(c)[0] for c in s.split(",")]
        except ValueError:
            return False
        return _looks_like_recording(names)
    return False


@register("generic-csv", "generic recording CSV: header `t[s],acc_x[m/s^2],...` with units in brackets",
          _sniff_csv)
def read_generic_csv(path: str | Path, *, units: Mapping[str, str] | None = None,
                     on_bad_line: str = "strict", axes: str | None = None) -> Dataset:
    """Read a generic recording CSV (docs/formats.md). `units` declares units the header lacks, by
    prefix (`{"acc": "g"}`), channel name or column name. `on_bad_line`: "strict" (error naming the
    first bad lines) or "skip" (drop them, reported in `metadata["bad_lines"]`). `axes`: the
    vector channels' axes by name (`FRU`, `NED`, …; or a `# body_axes: FRU` preamble line),
    converted to forward-left-up (`readers.axes`); the metadata then says `body_axes: FLU` (so a
    file written back and read again is not converted twice) and `body_axes_converted_from`. The
    units are checked against the readings (`readers.plausibility`: a warning in the notes)."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    lines = read_text(path, "text").splitlines()
    meta, h = split_preamble(path, lines)
    header = _csv_header(path, lines[h], h + 1)
    plan = _plan(path, header, units)
    table = parse_numeric_lines(lines[h + 1:], h + 2, plan.names, plan.required)
    ds = build_recording(path, plan, table.data, table.line_numbers, table.bad_lines, meta, on_bad_line,
                         "generic-csv")
    return declared_axes(path, ds, axes if axes is not None else meta.get(AXES_KEY))


AXES_KEY = "body_axes"  # the preamble key that names the vector channels' axes


def declared_axes(path: Path, ds: Dataset, axes: object) -> Dataset:
    """The dataset with its vector channels converted from the declared `axes` (None: as they
    are) and the unit plausibility warnings in its notes."""
    from ..errors import NavinterpError
    from ..model import VECTOR_CHANNELS
    from .axes import conversion_note, to_body
    from .plausibility import unit_warnings

    rec = ds.recording
    if axes is not None:
        vectors = [c for c in VECTOR_CHANNELS if c in rec and rec[c].axes and len(rec[c].axes) == 3]
        try:
            for c in vectors:
                rec.channels[c] = replace(rec[c], data=to_body(rec[c].data, str(axes)))
            note = conversion_note(str(axes), vectors)
        except NavinterpError as e:
            raise FormatError(path, str(e), field="axes") from None
        rec.metadata[AXES_KEY] = "FLU"
        rec.metadata["body_axes_converted_from"] = str(axes).upper()
        if note and vectors:
            ds.notes.append(note)
    ds.notes.extend(unit_warnings(rec))
    return ds


# ---------------------------------------------------------------- Parquet


def _sniff_parquet(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            if f.read(4) != b"PAR1":
                return False
        import pyarrow.parquet as pq

        names = [parse_header_name(n)[0] for n in pq.read_schema(path).names]
    except Exception:  # sniffing must never raise
        return False
    return _looks_like_recording(names)


@register("generic-parquet", "generic recording Parquet: the generic CSV's columns, units in the names "
          "or in the field metadata", _sniff_parquet)
def read_generic_parquet(path: str | Path, *, units: Mapping[str, str] | None = None,
                         on_bad_line: str = "strict") -> Dataset:
    """Read the generic columns from Parquet. A column's unit comes from `name[unit]` or its Arrow field
    metadata `unit`; schema metadata becomes recording metadata. Bad rows are numbered from 1."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    check_on_bad_line(on_bad_line)
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as e:
        raise FormatError(path, f"not a readable Parquet file ({e})") from None
    header = []
    for f in table.schema:
        name, unit = parse_header_name(f.name)
        if unit is None and f.metadata and b"unit" in f.metadata:
            unit = f.metadata[b"unit"].decode() or None
        header.append((name, unit))
    plan = _plan(path, header, units)
    n = table.num_rows
    data = np.empty((n, len(header)))
    bad: list[BadLine] = []
    required = set(plan.required)
    for j, (name, _) in enumerate(header):
        col = table.column(j)
        if not (pa.types.is_floating(col.type) or pa.types.is_integer(col.type) or pa.types.is_boolean(col.type)):
            raise FormatError(path, f"column {name!r} has type {col.type}; expected numbers", field=name)
        data[:, j] = col.cast(pa.float64()).to_numpy(zero_copy_only=False)
        if name in required:
            nulls = np.asarray(col.is_null().to_numpy(zero_copy_only=False), bool)
            for i in np.flatnonzero(~np.isfinite(data[:, j])):
                reason = "empty (null) value in a required column" if nulls[i] else \
                    f'value "{float(data[i, j])!r}" is not finite in a required column'
                bad.append(BadLine(int(i) + 1, reason, name))
    first: dict[int, BadLine] = {}
    for b in bad:  # one report per row: the first bad column
        first.setdefault(b.line, b)
    bad = sorted(first.values(), key=lambda b: b.line)
    keep = np.ones(n, bool)
    keep[[b.line - 1 for b in bad]] = False
    meta = {k.decode(): parse_metadata_value(v.decode()) for k, v in (table.schema.metadata or {}).items()
            if not k.startswith(b"ARROW:") and k != b"pandas"}
    return build_recording(path, plan, data[keep], np.flatnonzero(keep) + 1, bad, meta, on_bad_line,
                           "generic-parquet", row_word="row")
