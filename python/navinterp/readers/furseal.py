"""The northern fur seal recording of the R package TrackReconstruction: `rawdata.csv` (Date, Time at
1 s resolution, 16 rows per second, Depth at 1 Hz, raw magnetometer and accelerometer along
surge/sway/heave) and the GPS fixes `gpsdata02.csv` (DateTime, Latitude, Longitude) beside it.

Time: row k (0-based) of a second gets second + k/16. A partial *first* second is taken to be the
end of that second (logging began mid-second): its n rows get (16 - n + k)/16; a partial *last*
second is its beginning (k/16). Both are reported in `metadata["partial_seconds"]`; a partial
second inside the file, or one with more than 16 rows, is malformed. Clock times are read as UTC;
`metadata["epoch_unix_s"]` is t = 0.

Magnetometer and accelerometer stay in the file's raw units ("raw": they need per-axis
calibration) but are re-expressed on navinterp's body frame, forward-left-up (`readers.axes`; `raw`
keeps the values as logged): the magnetometer's surge, sway, heave point forward, right, down (FRD),
the accelerometer's backward, right, up (BRU, specific force). Both are right-handed triads, the
accelerometer turned 180° about the lateral axis against the magnetometer. The evidence, each checked
on the file by tests/readers/test_furseal.py:
(1) dip: the angle between the calibrated field and the specific force is the local dip (65.9°
    down, the package's figure) with an IQR of 8° only when the two sensors' sway axes point
    opposite ways (as logged: IQR 78°); the package's own example for this recording flips its
    sway magnetometer against the other five channels (`Standardize(1,1,-1,1,1,1,…)`);
(2) pitch: the surge accelerometer reads + while the depth grows: backwards, for a nose-down dive;
(3) handedness: (1) and (2) leave this frame or its mirror image (both sways negated); only this
    one makes both sensors right-handed, and only its dead reckoning fits the GPS fixes (segment
    misfits 190–620 m against 1.5–6.7 km at 1.5 m/s). The package's documentation ("Sway is the
    right to left axis") does not settle it.
Left open: a roll of 180° (upright FRD/BRU or on its back FLU/BLD) changes no heading, pitch or
track; upright is taken, the heave accelerometer reading +g on 71 % of the samples.
Depth (m) is a channel sampled at 1 Hz: NaN on the 15 rows per second without it.
Only GPS fixes inside the recording's span become `Fixes` (ENU about the first of them, heights
unknown: NaN); the others are counted, before and after, in metadata and notes.
"""

from __future__ import annotations

import calendar
import io
import math
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..errors import BadLine, FormatError, MalformedLinesError
from ..model import Channel, Dataset, Fixes, LocalFrame, Recording
from . import check_on_bad_line, head_text, register
from .axes import conversion_note, to_body
from .text import read_text

HEADER = "Date,Time,Depth,MagSurge,MagSway,MagHeave,AccSurge,AccSway,AccHeave"
RATE_HZ = 16
_AXES = ("x", "y", "z")
# the file's surge, sway, heave as body axes (see the module docstring for the evidence)
MAG_AXES = "FRD"
ACC_AXES = "BRU"
_MONTHS = {m: i for i, m in enumerate(("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct",
                                       "Nov", "Dec"), start=1)}


def _sniff(path: Path) -> bool:
    return head_text(path, 512).lstrip("\ufeff").startswith("Date,Time,Depth,MagSurge")


def _unix(date: str, clock: str) -> int | None:
    """Seconds since 1970 (UTC) of "22-Jul-2009" and "01:18:55", or None if malformed."""
    try:
        d, mon, y = date.split("-")
        h, mi, s = clock.split(":")
        if len(h) > 2 or len(mi) != 2 or len(s) != 2:
            return None
        tm = (int(y), _MONTHS[mon], int(d), int(h), int(mi), int(s))
    except (ValueError, KeyError):
        return None
    if not (1 <= tm[2] <= 31 and tm[3] < 24 and tm[4] < 60 and tm[5] < 61):
        return None
    return calendar.timegm((*tm, 0, 0, 0))


def _iso(sec: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(math.floor(sec))) + " UTC"


def read_furseal_raw(path: Path, on_bad_line: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                             list[BadLine], list[dict[str, Any]]]:
    """(whole seconds (unix s), sub-second k/16 offsets (s), values (N, 7), line numbers, bad lines, partial
    seconds at the ends) of rawdata.csv."""
    names = HEADER.split(",")
    bad: list[BadLine] = []
    secs, vals, lines = [], [], []
    with io.StringIO(read_text(path, "TrackReconstruction rawdata")) as f:
        head = f.readline().strip().lstrip("\ufeff")
        if head != HEADER:
            raise FormatError(path, f"header {head[:80]!r} is not {HEADER!r}", 1)
        for line, text in enumerate(f, start=2):
            p = text.rstrip("\r\n").split(",")
            if len(p) != 9:
                bad.append(BadLine(line, "empty line" if not text.strip() else f"{len(p)} fields, expected 9"))
                continue
            s = _unix(p[0], p[1])
            if s is None:
                bad.append(BadLine(line, f'"{p[0]},{p[1]}" is not a dd-Mon-yyyy,hh:mm:ss time', "Date,Time"))
                continue
            row = []
            for i in range(2, 9):
                x = p[i].strip()
                if i == 2 and x == "":
                    row.append(np.nan)  # depth is sampled once a second
                    continue
                try:
                    v = float(x)
                except ValueError:
                    bad.append(BadLine(line, f'field {i + 1} "{x}" is not a number', names[i]))
                    break
                if not math.isfinite(v):
                    bad.append(BadLine(line, f'field {i + 1} "{x}" is not finite', names[i]))
                    break
                row.append(v)
            else:
                secs.append(s)
                vals.append(row)
                lines.append(line)
    sec = np.array(secs, dtype=np.int64)
    lin = np.array(lines, dtype=np.int64)
    # group rows into seconds; times must not go backwards
    keep = np.ones(len(sec), dtype=bool)
    back = np.flatnonzero(np.diff(sec) < 0) + 1
    for i in back.tolist():
        keep[i] = False
        bad.append(BadLine(int(lin[i]), f"time {_iso(sec[i])[11:19]} is before {_iso(sec[i - 1])[11:19]} at line "
                           f"{lin[i - 1]}", "Time"))
    if back.size:
        # later rows of an out-of-order run are judged against the last good second
        good_max = np.maximum.accumulate(np.where(keep, sec, np.iinfo(np.int64).min))
        for i in np.flatnonzero(keep & (sec < good_max)).tolist():
            keep[i] = False
            bad.append(BadLine(int(lin[i]), f"time {_iso(sec[i])[11:19]} is before an earlier row", "Time"))
    sec_k, lin_k = sec[keep], lin[keep]
    starts = np.flatnonzero(np.r_[True, sec_k[1:] != sec_k[:-1]])
    counts = np.diff(np.r_[starts, len(sec_k)])
    sub = np.zeros(len(sec_k))
    partial = []
    row_ok = np.ones(len(sec_k), dtype=bool)
    for g, (st, c) in enumerate(zip(starts, counts, strict=True)):
        first, last = g == 0, g == len(starts) - 1
        if c > RATE_HZ or (c < RATE_HZ and not (first or last)):
            why = "more" if c > RATE_HZ else "fewer"
            for j in range(st, st + c):
                bad.append(BadLine(int(lin_k[j]), f"second {_iso(sec_k[st])[11:19]} has {c} rows, {why} than "
                                   f"{RATE_HZ} (lines {lin_k[st]}-{lin_k[st + c - 1]})", "Time"))
            row_ok[st:st + c] = False
            continue
        shift = RATE_HZ - c if (first and c < RATE_HZ and not last) else 0
        if c < RATE_HZ:
            partial.append({"which": "first" if first else "last", "second": _iso(sec_k[st]), "rows": int(c),
                            "lines": (int(lin_k[st]), int(lin_k[st + c - 1])),
                            "placed": "end of the second" if shift else "start of the second"})
        sub[st:st + c] = (np.arange(c) + shift) / RATE_HZ
    bad.sort(key=lambda b: b.line)
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use skip mode (--skip-bad-lines) to drop and report them")
    values = np.array(vals, dtype=np.float64).reshape(-1, 7)[keep][row_ok]
    return sec_k[row_ok], sub[row_ok], values, lin_k[row_ok], bad, partial


def read_gps(path: Path, on_bad_line: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[BadLine]]:
    """(unix s, lat, lon (°), line numbers), and bad lines, of gpsdata02.csv."""
    bad: list[BadLine] = []
    rows: list[tuple[float, float, float, int]] = []
    with io.StringIO(read_text(path, "TrackReconstruction GPS data")) as f:
        head = f.readline().strip().lstrip("\ufeff")
        if head.replace('"', "") != "DateTime,Latitude,Longitude":
            raise FormatError(path, f"header {head[:80]!r} is not 'DateTime,Latitude,Longitude'", 1)
        for line, text in enumerate(f, start=2):
            p = text.strip().replace('"', "").split(",")
            if len(p) != 3:
                bad.append(BadLine(line, "empty line" if not text.strip() else f"{len(p)} fields, expected 3"))
                continue
            dt = p[0].split(" ")
            s = _unix(dt[0], dt[1]) if len(dt) == 2 else None
            if s is None:
                bad.append(BadLine(line, f'"{p[0]}" is not a dd-Mon-yyyy hh:mm:ss time', "DateTime"))
                continue
            try:
                lat, lon = float(p[1]), float(p[2])
            except ValueError:
                bad.append(BadLine(line, f'"{p[1]},{p[2]}" is not a latitude,longitude pair', "Latitude"))
                continue
            if not (abs(lat) <= 90 and abs(lon) <= 180):
                bad.append(BadLine(line, f"latitude {lat}, longitude {lon} is not a position in degrees",
                                   "Latitude"))
                continue
            if rows and s <= rows[-1][0]:
                bad.append(BadLine(line, f"time {p[0]} is not after line {rows[-1][3]}", "DateTime"))
                continue
            rows.append((s, lat, lon, line))
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use skip mode (--skip-bad-lines) to drop and report them")
    a = np.array([r[:3] for r in rows], dtype=np.float64).reshape(-1, 3)
    return a[:, 0], a[:, 1], a[:, 2], np.array([r[3] for r in rows], dtype=np.int64), bad


@register("furseal", "TrackReconstruction fur seal rawdata.csv: 16 Hz raw mag/acc (surge, sway, heave), 1 Hz "
          "depth; GPS fixes from gpsdata02.csv beside it", _sniff)
def read_furseal(path: str | Path, *, gps: str | Path | Literal[False] | None = None,
                 on_bad_line: str = "strict") -> Dataset:
    """Read rawdata.csv and the GPS fixes of `gps` (default: gpsdata02.csv beside it; `gps=False`
    for none). `on_bad_line`: "strict" or "skip"."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    sec, sub, v, lines, bad, partial = read_furseal_raw(path, on_bad_line)
    if len(sec) < 2:
        raise FormatError(path, f"{len(sec)} usable rows; a recording needs at least 2")
    epoch = int(sec[0]) + float(sub[0])
    t = (sec - sec[0]).astype(np.float64) + (sub - sub[0])
    channels = {
        "magnetometer": Channel("magnetometer", to_body(v[:, 1:4], MAG_AXES), "raw", _AXES, raw=v[:, 1:4],
                                raw_unit="raw"),
        "accelerometer": Channel("accelerometer", to_body(v[:, 4:7], ACC_AXES), "raw", _AXES, raw=v[:, 4:7],
                                 raw_unit="raw"),
        "depth": Channel("depth", v[:, 0], "m"),
    }
    n_depth = int(np.isfinite(v[:, 0]).sum())
    meta = {
        "source": str(path),
        "format": "furseal",
        "time_base": f"second of the Time column + k/{RATE_HZ} for row k of that second",
        "epoch_unix_s": epoch,
        "epoch_text": _iso(epoch),
        "partial_seconds": partial,
        "n_depth_samples": n_depth,
        "bad_lines": bad,
        "n_bad_lines": len(bad),
        "line_numbers": lines,
        "body_frame": "forward-left-up; the file's surge, sway, heave are the magnetometer's forward, right, "
                      f"down ({MAG_AXES}), the accelerometer's backward, right, up ({ACC_AXES}); raw: as logged",
        "file_axes": {"magnetometer": MAG_AXES, "accelerometer": ACC_AXES},
        "units_note": "magnetometer and accelerometer are raw sensor units needing per-axis calibration",
    }
    notes = [str(b) for b in bad[:10]] + ([f"... {len(bad) - 10} more malformed lines"] if len(bad) > 10 else [])
    notes += [f"partial {p['which']} second {p['second']}: {p['rows']} rows (lines {p['lines'][0]}-"
              f"{p['lines'][1]}), placed at the {p['placed']}" for p in partial]
    notes += [n for n in (conversion_note(MAG_AXES, ["magnetometer"]), conversion_note(ACC_AXES, ["accelerometer"]))
              if n]
    notes.append(f"depth is sampled at 1 Hz: {n_depth} of {len(t)} rows have it, NaN between")
    rec = Recording(t, channels, meta)

    fixes = None
    if gps is not False:
        gps_path = Path(gps) if gps is not None else path.with_name("gpsdata02.csv")
        if not gps_path.is_file():
            raise FormatError(path, f"no GPS file {gps_path.name} beside it (give gps=PATH, or gps=False)")
        gt, lat, lon, glines, gbad = read_gps(gps_path, on_bad_line)
        rel = gt - epoch
        inside = (rel >= t[0]) & (rel <= t[-1])
        before, after = int(np.sum(rel < t[0])), int(np.sum(rel > t[-1]))
        meta.update(gps_source=str(gps_path), n_gps_fixes=len(gt), n_gps_inside=int(inside.sum()),
                    n_gps_before=before, n_gps_after=after, gps_bad_lines=gbad,
                    gps_outside_lines=glines[~inside])
        notes.append(f"{gps_path.name}: {len(gt)} fixes, {int(inside.sum())} inside the recording; "
                     f"{before} before and {after} after it not returned as fixes")
        notes += [f"{gps_path.name}: {b}" for b in gbad[:10]]
        if inside.any():
            origin = LocalFrame(float(lat[inside][0]), float(lon[inside][0]), 0.0)
            enu = origin.to_enu(lat[inside], lon[inside], np.zeros(int(inside.sum())))
            enu[:, 2] = np.nan  # the fix gives no height; depth is in the recording
            fixes = Fixes(t=rel[inside], position=enu, geodetic_origin=origin, frame_name="ENU",
                          extra={"latitude": lat[inside], "longitude": lon[inside]},
                          metadata={"source": str(gps_path), "line_numbers": glines[inside]})
    return Dataset(recording=rec, fixes=fixes, notes=notes)
