"""Microsoft Indoor Location Competition 2.0 smartphone logs: tab-separated `unix_ms TYPE_... values`
with `#` header lines (startTime, site, phone, one line per sensor with its name).

The recording's time vector is the accelerometer's stamps. Gyroscope, magnetometer (calibrated
and uncalibrated, with the uncalibrated bias columns) and rotation vector are taken as they are when
their stamps equal the accelerometer's (as in the published files), and are otherwise linearly
interpolated onto them (NaN outside their own span); `metadata["time_alignment"]` says which.
t = (unix ms - first accelerometer ms) / 1000; `metadata["epoch_unix_s"]` is t = 0 in unix seconds.
TYPE_WAYPOINT x y are Fixes in the floor-map frame (m, z unknown). Other TYPE_ lines (WIFI,
BEACON, ...) are counted per type in metadata, not read.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from ..errors import BadLine, FormatError, MalformedLinesError
from ..model import Channel, Dataset, Fixes, Recording
from . import check_on_bad_line, head_text, register
from .text import read_text

# type -> (channel name, number of values used, unit, axes)
_SENSORS = {
    "TYPE_ACCELEROMETER": ("accelerometer", 3, "m/s^2", ("x", "y", "z")),
    "TYPE_GYROSCOPE": ("gyroscope", 3, "rad/s", ("x", "y", "z")),
    "TYPE_MAGNETIC_FIELD": ("magnetometer", 3, "uT", ("x", "y", "z")),
    "TYPE_MAGNETIC_FIELD_UNCALIBRATED": ("magnetometer_uncalibrated", 6, "uT",
                                         ("x", "y", "z", "bias_x", "bias_y", "bias_z")),
    "TYPE_ROTATION_VECTOR": ("rotation_vector", 3, "1", ("x", "y", "z")),
}
_WAYPOINT = "TYPE_WAYPOINT"
FLOOR_FRAME = "floor map (x, y in m from the map's origin, site floor plan)"


def _sniff(path: Path) -> bool:
    return head_text(path, 1024).startswith("#\tstartTime")


def _header_int(kv: dict, key: str, path: Path | None, line: int | None) -> int:
    v = kv[key].strip()
    if not (v.isascii() and v.lstrip("-").isdigit()):
        raise FormatError(path or "ms-indoor trace", f"header {key}:{v!r} is not an integer", line, key)
    return int(v)


def _parse_header(text: str, meta: dict, path: Path | None = None, line: int | None = None) -> None:
    parts = [p for p in text[1:].strip().split("\t") if p]
    kv = dict(p.split(":", 1) for p in parts if ":" in p)
    if "startTime" in kv:
        meta["start_time_unix_ms"] = _header_int(kv, "startTime", path, line)
    elif "endTime" in kv:
        meta["end_time_unix_ms"] = _header_int(kv, "endTime", path, line)
    elif "name" in kv and "type" in kv:
        meta["sensors"][_header_int(kv, "type", path, line)] = {
            k: kv[k] for k in ("name", "vendor", "resolution", "maximumRange") if k in kv}
    else:
        meta["header"].update(kv)


@register("ms-indoor", "Indoor Location Competition 2.0 phone log: unix ms, TYPE_..., values (tab-separated)",
          _sniff)
def read_ms_indoor(path: str | Path, *, on_bad_line: str = "strict") -> Dataset:
    """Read one path file. `on_bad_line`: "strict" (error listing the bad lines) or "skip" (drop them,
    listed in `metadata["bad_lines"]`)."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    meta: dict = {"source": str(path), "format": "ms-indoor", "sensors": {}, "header": {}}
    bad: list[BadLine] = []
    data: dict[str, tuple[list, list, list]] = {k: ([], [], []) for k in [*_SENSORS, _WAYPOINT]}
    want = {k: v[1] for k, v in _SENSORS.items()} | {_WAYPOINT: 2}
    other: dict[str, int] = {}
    with io.StringIO(read_text(path, "ms-indoor log")) as f:
        for line, text in enumerate(f, start=1):
            text = text.rstrip("\r\n")
            if text.startswith("#"):
                _parse_header(text, meta, path, line)
                continue
            if not text.strip():
                bad.append(BadLine(line, "empty line"))
                continue
            p = text.split("\t")
            if len(p) < 2:
                bad.append(BadLine(line, f"{len(p)} fields, expected a time, a TYPE_ and values"))
                continue
            kind = p[1]
            if kind not in want:
                if not kind.startswith("TYPE_"):
                    bad.append(BadLine(line, f'field 2 "{kind}" is not a TYPE_ name', "type"))
                else:
                    other[kind] = other.get(kind, 0) + 1
                continue
            n = want[kind]
            if len(p) < 2 + n:
                bad.append(BadLine(line, f"{len(p)} fields, {kind} needs at least {2 + n}"))
                continue
            # unix ms: digits only (int() would take "1_0" and " +5") and below 1e15 ms (year 33658),
            # so that the stamps fit the int64 arrays
            if not (p[0].isascii() and p[0].isdigit() and len(p[0]) <= 15):
                bad.append(BadLine(line, f'field 1 "{p[0]}" is not a time in ms', "unix_ms"))
                continue
            ms = int(p[0])
            vals = []
            for i in range(n):
                try:
                    v = float(p[2 + i])
                except ValueError:
                    bad.append(BadLine(line, f'field {3 + i} "{p[2 + i]}" is not a number', f"{kind} value {i + 1}"))
                    break
                if not math.isfinite(v):
                    bad.append(BadLine(line, f'field {3 + i} "{p[2 + i]}" is not finite', f"{kind} value {i + 1}"))
                    break
                vals.append(v)
            else:
                ts, vs, ls = data[kind]
                if ts and ms <= ts[-1]:
                    what = "repeats" if ms == ts[-1] else "is before"
                    bad.append(BadLine(line, f"{kind} time {ms} ms {what} {ts[-1]} ms at line {ls[-1]}", "unix_ms"))
                    continue
                ts.append(ms)
                vs.append(vals)
                ls.append(line)
    bad.sort(key=lambda b: b.line)
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use skip mode (--skip-bad-lines) to drop and report them")
    acc_ms = np.array(data["TYPE_ACCELEROMETER"][0], dtype=np.int64)
    if len(acc_ms) < 2:
        raise FormatError(path, f"{len(acc_ms)} TYPE_ACCELEROMETER samples; a recording needs at least 2")
    epoch_ms = int(acc_ms[0])
    t = (acc_ms - epoch_ms) * 1e-3
    channels: dict[str, Channel] = {}
    alignment: dict[str, str] = {}
    for kind, (name, _n, unit, axes) in _SENSORS.items():
        ms_k = np.array(data[kind][0], dtype=np.int64)
        if ms_k.size == 0:
            continue
        values = np.array(data[kind][1], dtype=np.float64)
        if np.array_equal(ms_k, acc_ms):
            alignment[name] = "same stamps as the accelerometer"
        else:
            tk = (ms_k - epoch_ms) * 1e-3
            values = np.column_stack([np.interp(t, tk, values[:, j], left=np.nan, right=np.nan)
                                      for j in range(values.shape[1])])
            alignment[name] = (f"{ms_k.size} own stamps, linearly interpolated onto the accelerometer's "
                               f"(NaN outside {tk[0]:.3f} .. {tk[-1]:.3f} s)")
        channels[name] = Channel(name, values, unit, axes)
    for k in ("accelerometer", "gyroscope", "magnetometer"):
        if k not in channels:
            raise FormatError(path, f"no {k} samples (TYPE_{k.upper()})")

    fixes = None
    notes = [str(b) for b in bad[:10]] + ([f"... {len(bad) - 10} more malformed lines"] if len(bad) > 10 else [])
    wp_ms, wp, wp_lines = data[_WAYPOINT]
    if wp_ms:
        xy = np.array(wp, dtype=np.float64)
        fixes = Fixes(t=(np.array(wp_ms, dtype=np.int64) - epoch_ms) * 1e-3,
                      position=np.column_stack([xy, np.full(len(xy), np.nan)]), frame_name=FLOOR_FRAME,
                      metadata={"source": str(path), "line_numbers": np.array(wp_lines)})
        out = fixes.outside(float(t[0]), float(t[-1]))
        notes.append(f"{len(fixes)} waypoints; {out.size} outside the sensor time span (kept)")
    meta.update({
        "time_base": "accelerometer stamps (unix ms)",
        "epoch_unix_s": epoch_ms / 1000.0,
        "time_alignment": alignment,
        "other_types": dict(sorted(other.items())),
        "bad_lines": bad,
        "n_bad_lines": len(bad),
        "line_numbers": np.array(data["TYPE_ACCELEROMETER"][2], dtype=np.int64),
        "body_frame": "Android device frame (x right, y up the screen, z out of the screen)",
    })
    if other:
        notes.append("not read: " + ", ".join(f"{k} {v}" for k, v in sorted(other.items())))
    return Dataset(recording=Recording(t, channels, meta), fixes=fixes, notes=notes)
