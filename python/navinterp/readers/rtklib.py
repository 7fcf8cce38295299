"""rtklibexplorer's GNSS + IMU logs: `imu_*.csv` (acc in g, gyro in deg/s, IMU ms counter), the
RTKLIB time-tag file `imu_*.csv.tag` beside it, and the RTKLIB solution `gnss_*_sf.pos`.

Time convention: GPST as RTKLIB keeps it (`gtime_t.time`): seconds since 1970-01-01 00:00:00 counted
on the GPS time scale without leap seconds (GPST = UTC + 18 s in 2025). `metadata["epoch_gpst"]` is
that count at t = 0 (the first kept IMU sample); fixes from the .pos are put on the same time base.

The IMU has no clock of its own beyond its ms counter. The .tag records, for each serial read, the
logger's ms since its start and the byte offset reached in the stream (offsets count CRLF line ends;
the stored csv has LF only). Each line completed by a read is stamped with that read's time; a
linear fit of the counter to those stamps gives GPST for every line (residual in metadata). The
stamps are arrival times, so the fit includes the mean transfer latency; the publisher's own
"IMU logging delay" of -0.125 s is noted in metadata, not applied.

Rows that repeat all six values of the previous row under a new counter are stale re-reads (the
logger polls faster than the sensor updates: in walk_0827 one row in three); by default they are
dropped (`repeated_values="drop"`) and listed, since their counter is the read time, not the sample
time. Exact duplicate lines are dropped and listed; a repeated or backwards counter with different
values is a malformed line.
"""

from __future__ import annotations

import calendar
import io
import math
import re
import struct
from pathlib import Path

import numpy as np

from ..errors import BadLine, FormatError, MalformedLinesError
from ..model import Channel, Dataset, Fixes, LocalFrame, Recording
from ..units import to_si
from . import check_on_bad_line, head_text, register
from .text import read_text

_FIELDS = ("acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z", "counter")
_NUM = re.compile(r"^\s*-?\d+(\.\d*)?\s*$")
TAG_HEADER_BYTES = 60
TAG_RECORDS_START = 76
PUBLISHER_MOUNTING = ("IMU mounted rotated roll 180 deg, pitch 0 deg, yaw 180 deg (plus a misalignment of "
                      "(0, -6.79, 5.35) deg) to the car body, per the publisher's processing; axes here are "
                      "the IMU's own, as logged")
PUBLISHER_LOGGING_DELAY_S = -0.125


def _tag_path(csv: Path) -> Path:
    return csv.with_name(csv.name + ".tag")


def _sniff(path: Path) -> bool:
    if not _tag_path(path).is_file():
        return False
    lines = head_text(path).splitlines()[1:-1]  # first and last may be cut
    body = [ln for ln in lines if ln.strip()][:10]
    if not body:
        return False
    ok = sum(len(f := ln.split(",")) == 7 and all(_NUM.match(x) for x in f) for ln in body)
    return ok >= 0.6 * len(body)


def _number(text: str, i: int, name: str, line: int, bad: list[BadLine]) -> float | None:
    try:
        v = float(text)
    except ValueError:
        bad.append(BadLine(line, f'field {i} "{text.strip()}" is not a number', name))
        return None
    if not math.isfinite(v):
        bad.append(BadLine(line, f'field {i} "{text.strip()}" is not finite', name))
        return None
    return v


def read_tag(path: str | Path, on_bad_line: str = "strict") -> dict:
    """An RTKLIB time-tag file: header text, start time (GPST s, split int + fraction) and the
    (ms since start, byte offset) records. A cut-off last record is an error, or dropped and
    reported in skip mode."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    data = path.read_bytes()
    if len(data) < TAG_RECORDS_START:
        raise FormatError(path, f"truncated time-tag file: {len(data)} bytes, the header needs {TAG_RECORDS_START}")
    header = data[:TAG_HEADER_BYTES].split(b"\x00", 1)[0].decode("ascii", errors="replace")
    if not header.startswith("TIMETAG"):
        raise FormatError(path, f"not an RTKLIB time-tag file: header {header[:20]!r} does not start with TIMETAG")
    (sec,) = struct.unpack_from("<I", data, 64)
    (frac,) = struct.unpack_from("<d", data, 68)
    if not (math.isfinite(frac) and 0.0 <= frac < 1.0):
        raise FormatError(path, f"start-time fraction {frac!r} at byte 68 is not in [0, 1)")
    tail = (len(data) - TAG_RECORDS_START) % 8
    notes = []
    if tail:
        n_full = (len(data) - TAG_RECORDS_START) // 8
        msg = (f"truncated time-tag file: {tail} bytes after record {n_full} (byte {len(data) - tail}), "
               "a record needs 8")
        if on_bad_line == "strict":
            raise FormatError(path, msg + "; use skip mode to drop the partial record")
        notes.append(msg + " (dropped)")
    rec = np.frombuffer(data, dtype="<u4", offset=TAG_RECORDS_START,
                        count=2 * ((len(data) - TAG_RECORDS_START) // 8)).reshape(-1, 2).astype(np.int64)
    if len(rec) < 2:
        raise FormatError(path, f"time-tag file has {len(rec)} records; a time fit needs at least 2")
    for col, what in ((0, "time (ms)"), (1, "byte offset")):
        back = np.flatnonzero(np.diff(rec[:, col]) < 0)
        if back.size:
            i = int(back[0]) + 1
            raise FormatError(path, f"record {i} {what} {rec[i, col]} is before record {i - 1}'s {rec[i - 1, col]}")
    return {"header": header, "start_sec": int(sec), "start_frac": float(frac), "records": rec, "notes": notes}


def _parse_imu_csv(path: Path, on_bad_line: str, repeated_values: str) -> dict:
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    ends_lf = raw.endswith(b"\n")
    if ends_lf:
        lines.pop()  # the empty piece after the final line end is not a line
    n = len(lines)
    bad: list[BadLine] = []
    rows, numbers, ends_crlf = [], [], []
    offset = 0
    for k, b in enumerate(lines):
        line = k + 1
        offset += len(b) + (2 if (ends_lf or line < n) else 0)  # the logged stream had CRLF
        text = b.decode("ascii", errors="replace").rstrip("\r")
        parts = text.split(",")
        if len(parts) != 7:
            edge = "first" if line == 1 else "last" if (line == n and not ends_lf) else None
            reason = "empty line" if not text.strip() else f"{len(parts)} fields, expected 7"
            bad.append(BadLine(line, reason, truncated=edge))
            continue
        before = len(bad)
        vals = [_number(p, i + 1, _FIELDS[i], line, bad) for i, p in enumerate(parts)]
        if len(bad) > before:
            continue
        rows.append(vals)
        numbers.append(line)
        ends_crlf.append(offset)
    a = np.array(rows, dtype=np.float64).reshape(-1, 7)
    line_numbers = np.array(numbers, dtype=np.int64)
    crlf_ends = np.array(ends_crlf, dtype=np.int64)

    # counter order, exact duplicates and stale re-reads
    keep = np.ones(len(a), dtype=bool)
    timed = np.ones(len(a), dtype=bool)  # lines whose counter may enter the time fit
    duplicate_lines, repeated_lines = [], []
    last = -1
    for i in range(len(a)):
        if last < 0:
            last = i
            continue
        c, pc = a[i, 6], a[last, 6]
        if c == pc:
            keep[i] = timed[i] = False
            if np.array_equal(a[i], a[last]):
                duplicate_lines.append(int(line_numbers[i]))
            else:
                bad.append(BadLine(int(line_numbers[i]), f"IMU counter {c:.0f} repeats line {line_numbers[last]} with "
                                   "different values", "counter"))
            continue
        if c < pc:
            keep[i] = timed[i] = False
            bad.append(BadLine(int(line_numbers[i]), f"IMU counter {c:.0f} is before {pc:.0f} "
                               f"at line {line_numbers[last]}",
                               "counter"))
            continue
        if repeated_values == "drop" and np.array_equal(a[i, :6], a[last, :6]):
            keep[i] = False
            repeated_lines.append(int(line_numbers[i]))
            continue  # `last` stays at the first read of this sample
        last = i
    bad.sort(key=lambda b: b.line)
    serious = [b for b in bad if b.truncated is None]
    if serious and on_bad_line == "strict":
        raise MalformedLinesError(path, serious, hint="; use skip mode (--skip-bad-lines) to drop and report them")
    return {"values": a, "line_numbers": line_numbers, "ends_crlf": crlf_ends, "keep": keep, "bad_lines": bad,
            "duplicate_lines": duplicate_lines, "repeated_value_lines": repeated_lines, "n_lines": n,
            "stream_bytes": offset, "timed": timed}


def _fit_counter(counter: np.ndarray, ends_crlf: np.ndarray, tag: dict) -> dict:
    """GPST (s after tag start second) = slope * counter + intercept, fitted on the last line
    completed by each read."""
    ms, off = tag["records"][:, 0], tag["records"][:, 1]
    # index of the last line whose end the read j had reached
    last_line = np.searchsorted(ends_crlf, off, side="right") - 1
    use = last_line >= 0
    use[1:] &= last_line[1:] != last_line[:-1]  # only the read that completed the line
    x = counter[last_line[use]]
    y = tag["start_frac"] + ms[use] * 1e-3
    if len(x) < 2:
        raise FormatError("time tag", "fewer than two tag records fall on complete IMU lines")
    xc = x - x[0]  # centre: counters are large
    slope, icpt = np.polyfit(xc, y, 1)
    res = y - (slope * xc + icpt)
    return {"slope": float(slope), "intercept": float(icpt - slope * x[0]), "x0": float(x[0]),
            "icpt_c": float(icpt), "n": len(x), "rms": float(np.sqrt(np.mean(res**2))),
            "max": float(np.max(np.abs(res))), "n_records": len(ms)}


def gpst_string(sec: float) -> str:
    whole = math.floor(sec)
    import time

    return time.strftime("%Y/%m/%d %H:%M:%S", time.gmtime(whole)) + f"{sec - whole:.3f}"[1:] + " GPST"


@register("rtklib-gnss-imu",
          "rtklibexplorer IMU csv (acc g, gyro deg/s, ms counter) with its RTKLIB .tag and .pos solution",
          _sniff)
def read_rtklib_imu(
    path: str | Path,
    *,
    tag: str | Path | None = None,
    pos: str | Path | None = None,
    on_bad_line: str = "strict",
    repeated_values: str = "drop",
) -> Dataset:
    """Read `imu_*.csv` with the `.tag` beside it and the one `gnss_*.pos` in its folder (or the
    given paths; `pos=False` reads no fixes). `on_bad_line`: "strict" or "skip".
    `repeated_values`: "drop" stale re-reads (default) or "keep" them."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    if repeated_values not in ("drop", "keep"):
        raise ValueError(f"repeated_values must be 'drop' or 'keep', got {repeated_values!r}")
    tag_path = Path(tag) if tag is not None else _tag_path(path)
    if not tag_path.is_file():
        raise FormatError(path, f"no time-tag file {tag_path.name} beside it (give tag=PATH)")
    tg = read_tag(tag_path, on_bad_line)
    p = _parse_imu_csv(path, on_bad_line, repeated_values)
    a, keep = p["values"], p["keep"]
    if keep.sum() < 2:
        raise FormatError(path, f"only {int(keep.sum())} usable IMU lines")
    if tg["records"][-1, 1] > p["stream_bytes"]:
        raise FormatError(tag_path, f"last tag record points at byte {tg['records'][-1, 1]}, beyond the "
                                    f"{p['stream_bytes']} bytes of {path.name} (counted with CRLF line ends)")
    fit = _fit_counter(a[p["timed"], 6], p["ends_crlf"][p["timed"]], tg)
    counter = a[keep, 6]
    rel = fit["slope"] * (counter - fit["x0"]) + fit["icpt_c"]  # s after tag start second
    t = rel - rel[0]
    epoch = tg["start_sec"] + float(rel[0])

    acc = to_si(a[keep, 0:3], "g", "acceleration")
    gyr = to_si(a[keep, 3:6], "deg/s", "angular_rate")
    channels = {
        "accelerometer": Channel("accelerometer", acc, "m/s^2", ("x", "y", "z"), raw=a[keep, 0:3], raw_unit="g"),
        "gyroscope": Channel("gyroscope", gyr, "rad/s", ("x", "y", "z"), raw=a[keep, 3:6], raw_unit="deg/s"),
    }
    bad = p["bad_lines"]
    meta = {
        "source": str(path),
        "format": "rtklib-gnss-imu",
        "tag_source": str(tag_path),
        "tag_header": tg["header"],
        "time_base": "GPST from a linear fit of the IMU ms counter to the .tag read times",
        "epoch_gpst": epoch,
        "epoch_gpst_parts": (tg["start_sec"], float(rel[0])),
        "epoch_gpst_text": gpst_string(epoch),
        "time_convention": "t = GPST - epoch_gpst; GPST as seconds since 1970-01-01 on the GPS scale "
                           "(RTKLIB gtime_t, no leap seconds)",
        "counter_fit": {"seconds_per_count": fit["slope"], "clock_rate_ppm": (fit["slope"] / 1e-3 - 1) * 1e6,
                        "n_points": fit["n"], "n_tag_records": fit["n_records"],
                        "residual_rms_s": fit["rms"], "residual_max_s": fit["max"]},
        "n_lines": p["n_lines"],
        "line_numbers": p["line_numbers"][keep],
        "counter": counter,
        "bad_lines": bad,
        "n_bad_lines": len(bad),
        "duplicate_lines": p["duplicate_lines"],
        "n_duplicate_lines": len(p["duplicate_lines"]),
        "repeated_values": repeated_values,
        "repeated_value_lines": p["repeated_value_lines"],
        "n_repeated_value_lines": len(p["repeated_value_lines"]),
        "body_frame": "IMU axes as logged (x, y, z)",
        "publisher_mounting": PUBLISHER_MOUNTING,
        "publisher_logging_delay_s": PUBLISHER_LOGGING_DELAY_S,
    }
    notes = [str(b) for b in bad[:10]] + ([f"... {len(bad) - 10} more malformed lines"] if len(bad) > 10 else [])
    notes += tg["notes"]
    if p["duplicate_lines"]:
        notes.append(f"{len(p['duplicate_lines'])} exact duplicate lines dropped (lines "
                     f"{_short(p['duplicate_lines'])})")
    if p["repeated_value_lines"]:
        notes.append(f"{len(p['repeated_value_lines'])} stale re-reads dropped: rows repeating all six values of "
                     f"the row before under a new counter (lines {_short(p['repeated_value_lines'])})")
    notes.append(f"counter-to-GPST fit over {fit['n']} tag reads: residual rms {fit['rms'] * 1e3:.2f} ms, "
                 f"max {fit['max'] * 1e3:.2f} ms")
    rec = Recording(t, channels, meta)

    fixes = None
    if pos is not False:
        pos_path = Path(pos) if pos is not None else _find_pos(path)
        if pos_path is not None:
            fixes = read_rtklib_pos(pos_path, epoch_gpst=epoch, on_bad_line=on_bad_line)
            meta["pos_source"] = str(pos_path)
            out = fixes.outside(float(t[0]), float(t[-1]))
            notes.append(f"{len(fixes)} fixes from {pos_path.name}; {out.size} of them outside the IMU "
                         f"recording's time span (kept)")
            notes += [f"{pos_path.name}: {b}" for b in fixes.metadata["bad_lines"][:10]]
        else:
            notes.append(f"no gnss_*.pos solution found in {path.parent}")
    return Dataset(recording=rec, fixes=fixes, notes=notes)


def _short(lines: list[int], n: int = 10) -> str:
    return ", ".join(map(str, lines[:n])) + (", ..." if len(lines) > n else "")


def _find_pos(csv: Path) -> Path | None:
    found = sorted(csv.parent.glob("*.pos"))
    if len(found) > 1:
        raise FormatError(csv, f"several .pos files beside it ({', '.join(f.name for f in found)}); give pos=PATH")
    return found[0] if found else None


_POS_COLUMNS = {"latitude(deg)": "lat", "longitude(deg)": "lon", "height(m)": "h", "Q": "Q", "ns": "ns",
                "sdn(m)": "sdn", "sde(m)": "sde", "sdu(m)": "sdu", "sdne(m)": "sdne", "sdeu(m)": "sdeu",
                "sdun(m)": "sdun", "age(s)": "age", "ratio": "ratio", "vn(m/s)": "vn", "ve(m/s)": "ve",
                "vu(m/s)": "vu", "sdvn": "sdvn", "sdve": "sdve", "sdvu": "sdvu", "sdvne": "sdvne",
                "sdveu": "sdveu", "sdvun": "sdvun"}
_DATE = re.compile(r"^(\d{4})/(\d{2})/(\d{2})$")
_TIME = re.compile(r"^(\d{2}):(\d{2}):(\d{2}(?:\.\d*)?)$")


def _pos_time(d: str, t: str) -> tuple[int, float] | None:
    """(whole GPST seconds since 1970, fraction) of "yyyy/mm/dd hh:mm:ss.sss", or of "week tow"."""
    md, mt = _DATE.match(d), _TIME.match(t)
    if md and mt:
        year, month, day, hour, minute = (int(x) for x in (*md.groups(), *mt.groups()[:2]))
        s = float(mt.group(3))
        # a calendar date and time of day (GPST has no leap seconds); timegm would wrap day 40
        if not (1 <= month <= 12 and 1 <= day <= calendar.monthrange(year, month)[1] and hour < 24
                and minute < 60 and s < 60):
            return None
        whole = calendar.timegm((year, month, day, hour, minute, 0, 0, 0, 0))
        return whole + int(s), s - int(s)
    if d.isascii() and d.isdigit() and len(d) <= 5:
        try:
            tow = float(t)
        except ValueError:
            return None
        if not 0 <= tow < 604800:  # seconds of the GPS week (also refuses nan, inf)
            return None
        whole = 315964800 + int(d) * 604800  # GPS week 0 began 1980-01-06
        return whole + int(tow), tow - int(tow)
    return None


def read_rtklib_pos(path: str | Path, origin: LocalFrame | None = None, *, epoch_gpst: float | None = None,
                    on_bad_line: str = "strict") -> Fixes:
    """An RTKLIB solution (lat/lon/height in degrees, GPST) as Fixes in ENU about `origin` (default:
    the first solution). t = GPST - `epoch_gpst` (default: the first solution's GPST, which is kept in
    `metadata["epoch_gpst"]`). σ per axis from sde, sdn, sdu; velocity (ve, vn, vu) and its σ where the
    file has them; Q (1 fixed, 2 float, ...), ns and the other columns in `extra`."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    names: list[str] | None = None
    bad: list[BadLine] = []
    rows, tsec, tfrac, numbers = [], [], [], []
    with io.StringIO(read_text(path, "RTKLIB solution")) as f:
        for line, text in enumerate(f, start=1):
            s = text.strip()
            if s.startswith("%"):
                toks = s[1:].split()
                if toks and toks[0] in ("GPST", "UTC", "JST") and len(toks) > 3:
                    if toks[0] != "GPST":
                        raise FormatError(path, f"solution time system {toks[0]}; only GPST is read", line)
                    if toks[1:4] != ["latitude(deg)", "longitude(deg)", "height(m)"]:
                        raise FormatError(path, f"position columns {' '.join(toks[1:4])!r}; only latitude(deg) "
                                                "longitude(deg) height(m) solutions are read", line)
                    names = [_POS_COLUMNS.get(x, x) for x in toks[1:]]
                    dup = sorted({n for n in names if names.count(n) > 1})
                    if dup:
                        raise FormatError(path, f"column header names {', '.join(dup)} twice", line)
                continue
            if not s:
                bad.append(BadLine(line, "empty line"))
                continue
            if names is None:
                raise FormatError(path, "no '%  GPST latitude(deg) ...' column header before the first solution",
                                  line)
            toks = s.split()
            if len(toks) != len(names) + 2:
                bad.append(BadLine(line, f"{len(toks)} fields, expected {len(names) + 2}"))
                continue
            tt = _pos_time(toks[0], toks[1])
            if tt is None:
                bad.append(BadLine(line, f'"{toks[0]} {toks[1]}" is not a GPST date and time', "GPST"))
                continue
            before = len(bad)
            vals = [_number(x, i + 3, names[i], line, bad) for i, x in enumerate(toks[2:])]
            if len(bad) > before:
                continue
            rows.append(vals)
            tsec.append(tt[0])
            tfrac.append(tt[1])
            numbers.append(line)
    if names is None:
        raise FormatError(path, "no '%  GPST latitude(deg) ...' column header: not an RTKLIB solution file")
    a = np.array(rows, dtype=np.float64).reshape(-1, len(names))
    tsec_a = np.array(tsec, dtype=np.int64)
    tfrac_a = np.array(tfrac, dtype=np.float64)
    numbers_a = np.array(numbers, dtype=np.int64)
    if len(a) == 0:
        raise FormatError(path, "no solutions")
    if epoch_gpst is None:
        e_int, e_frac = int(tsec_a[0]), float(tfrac_a[0])
    else:
        e_int = math.floor(epoch_gpst)
        e_frac = float(epoch_gpst - e_int)
    t = (tsec_a - e_int).astype(np.float64) + (tfrac_a - e_frac)
    keep = np.ones(len(t), dtype=bool)
    last = 0
    for i in range(1, len(t)):
        if t[i] <= t[last]:
            keep[i] = False
            what = "repeats the time of" if t[i] == t[last] else "is before"
            bad.append(BadLine(int(numbers_a[i]), f"time {toks_time(tsec_a[i], tfrac_a[i])} {what} line "
                               f"{numbers_a[last]}", "GPST"))
        else:
            last = i
    bad.sort(key=lambda b: b.line)
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use skip mode (--skip-bad-lines) to drop and report them")
    a, t, numbers_a = a[keep], t[keep], numbers_a[keep]
    col = {n: a[:, i] for i, n in enumerate(names)}
    if origin is None:
        origin = LocalFrame(float(col["lat"][0]), float(col["lon"][0]), float(col["h"][0]))
    enu = origin.to_enu(col["lat"], col["lon"], col["h"])

    def trio(e: str, n: str, u: str) -> np.ndarray | None:
        if not all(k in col for k in (e, n, u)):
            return None
        m = np.column_stack([col[e], col[n], col[u]])
        return m

    sigma = trio("sde", "sdn", "sdu")
    n_nonpos = 0
    if sigma is not None:
        n_nonpos = int(np.sum(sigma <= 0))
        sigma = np.where(sigma > 0, sigma, np.nan)  # RTKLIB writes 0 where it has no estimate
    vel_sigma = trio("sdve", "sdvn", "sdvu")
    if vel_sigma is not None:
        vel_sigma = np.where(vel_sigma > 0, vel_sigma, np.nan)
    extra = {k: v for k, v in col.items() if k not in ("lat", "lon", "h", "sde", "sdn", "sdu", "ve", "vn", "vu",
                                                       "sdve", "sdvn", "sdvu")}
    for k in ("Q", "ns"):
        if k in extra:
            extra[k] = extra[k].astype(np.int64)
    extra["latitude"], extra["longitude"], extra["height"] = col["lat"], col["lon"], col["h"]
    q = extra.get("Q")
    meta = {
        "source": str(path),
        "format": "rtklib-pos",
        "epoch_gpst": e_int + e_frac,
        "epoch_gpst_text": gpst_string(e_int + e_frac),
        "time_convention": "t = GPST - epoch_gpst",
        "line_numbers": numbers_a,
        "bad_lines": bad,
        "n_bad_lines": len(bad),
        "n_sigma_not_positive": n_nonpos,
        "n_fixed": int(np.sum(q == 1)) if q is not None else None,
        "n_float": int(np.sum(q == 2)) if q is not None else None,
    }
    return Fixes(t=t, position=enu, sigma=sigma,  # type: ignore[arg-type]  # None: not given
                 velocity=trio("ve", "vn", "vu"), velocity_sigma=vel_sigma,
                 geodetic_origin=origin, frame_name="ENU", extra=extra, metadata=meta)


def toks_time(whole: int, frac: float) -> str:
    return gpst_string(whole + frac).removesuffix(" GPST")
