"""tagtools NetCDF tag files (animaltags tagtools' `save_nc` layout), read with h5netcdf (NetCDF-4
on h5py).

Layout: one variable per sensor, regularly sampled from the start of the recording, with the
attributes `sampling_rate` (Hz), `units`, `axes` (the axis name, e.g. FRU: tagtools' own
forward-right-up, left-handed) and `frame` ("tag" or "animal"). Read: A → accelerometer (m/s² or
g), M → magnetometer (µT), G → gyroscope (rad/s or deg/s), P → depth (m; tagtools' P is depth in
metres of water, positive down), T → temperature (°C), S → speed (m/s). POS (n × 3: time s since
the start, latitude °, longitude °) → fixes, ENU about the first (heights unknown). Global
attributes go to metadata.

Time base: sample k of the fastest vector sensor (accelerometer, magnetometer, gyroscope) at
k / its rate. A vector sensor sampled slower is interpolated linearly onto it (noted); a scalar
one (depth, temperature, speed) is placed on the base samples nearest its own times and NaN
between (a 1 Hz depth on a 5 Hz base: every fifth sample). Samples of a slower sensor beyond the
base's span are dropped with a note. Vector axes are converted to forward-left-up
(`readers.axes`; a left-handed FRU with a note). Variables with a `sampling_rate` that are not
among the above are named in a note, not read. Units are checked against the readings
(`readers.plausibility`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError, NavinterpError
from ..model import Channel, Dataset, Fixes, LocalFrame, Recording
from ..units import to_si
from . import check_on_bad_line, register
from .axes import conversion_note, to_body
from .plausibility import unit_warnings

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
# tagtools variable -> (channel, quantity, vector?)
SENSORS = {"A": ("accelerometer", "acceleration", True), "M": ("magnetometer", "magnetic_field", True),
           "G": ("gyroscope", "angular_rate", True), "P": ("depth", "length", False),
           "T": ("temperature", "temperature", False), "S": ("speed", "speed", False)}
# tagtools' unit spellings -> navinterp's
UNIT_NAMES = {"m/s2": "m/s^2", "m/s^2": "m/s^2", "g": "g", "ut": "uT", "µt": "uT", "microtesla": "uT", "nt": "nT",
              "m": "m", "meters": "m", "metres": "m", "m h2o": "m", "mh2o": "m", "rad/s": "rad/s", "deg/s": "deg/s",
              "degc": "degC", "c": "degC", "celsius": "degC", "m/s": "m/s"}


def _text(v: Any) -> str:
    if isinstance(v, bytes):
        return v.decode("utf-8", errors="replace")
    if isinstance(v, np.ndarray):
        return _text(v.item()) if v.size == 1 else str(v.tolist())
    return str(v)


def _sniff(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            if f.read(8) != HDF5_SIGNATURE:
                return False
    except OSError:  # sniffing must never raise for a file it cannot read
        return False
    # the HDF5 part in the time-limited child too: a damaged file hangs detection as it hangs reading
    return bool(_with_time_limit(_has_sensor_variables, Path(path)))


def _has_sensor_variables(path: Path) -> bool:
    try:
        import h5netcdf

        with h5netcdf.File(path, "r") as nc:
            return any("sampling_rate" in nc.variables[v].attrs for v in nc.variables if v in SENSORS)
    except Exception:  # not a tag file (or not one that opens): another reader's, or none
        return False


def _unit(path: Path, name: str, attrs, quantity: str) -> str:
    if "units" not in attrs:
        raise FormatError(path, f"variable {name} has no `units` attribute", field=name)
    raw = _text(attrs["units"]).strip()
    unit = UNIT_NAMES.get(raw.lower().replace("²", "2"))
    if unit is None:
        raise FormatError(path, f"variable {name}: unit {raw!r} is not one navinterp reads for {quantity} "
                          f"(tagtools spellings: {', '.join(sorted(UNIT_NAMES))})", field=name)
    try:
        to_si(np.zeros(1), unit, quantity)
    except ValueError as e:  # a unit of another quantity (µT on the accelerometer)
        raise FormatError(path, f"variable {name}: {e}", field=name) from None
    return unit


def _rate(path: Path, name: str, attrs) -> float:
    try:
        fs = float(np.asarray(attrs["sampling_rate"]).reshape(-1)[0])
    except (KeyError, ValueError, IndexError):
        raise FormatError(path, f"variable {name} has no numeric `sampling_rate` attribute", field=name) from None
    if not (np.isfinite(fs) and fs > 0):
        raise FormatError(path, f"variable {name}: sampling_rate {fs!r} Hz is not a positive rate", field=name)
    unit = _text(attrs.get("sampling_rate_units", "Hz")).strip()
    if unit.lower() != "hz":
        raise FormatError(path, f"variable {name}: sampling_rate_units {unit!r}; expected Hz", field=name)
    return fs


@register("tagtools-nc", "tagtools NetCDF tag file (.nc): sensor variables A, M, G, P, T, S with sampling_rate, "
          "units, axes, frame; POS (time, lat, lon) as fixes", _sniff)
def read_tagtools_nc(path: str | Path, *, on_bad_line: str = "strict") -> Dataset:
    """Read a tagtools NetCDF file (see the module). `on_bad_line` is accepted for a uniform
    interface: a NetCDF file has no lines; a non-finite vector sample is an error naming it."""

    path = Path(path)
    check_on_bad_line(on_bad_line)
    sensors, pos, meta, other = _read_with_time_limit(path)
    return _dataset(path, sensors, pos, meta, other, [])


# how long (s) the HDF5 library may take over one file before the read is abandoned: a damaged
# attribute header can make it loop without end (found by fuzzing), and C code cannot be interrupted
READ_TIME_LIMIT_S = 120.0


def _read_with_time_limit(path: Path) -> tuple[dict, np.ndarray | None, dict[str, Any], list[str]]:
    return _with_time_limit(_open_and_read, path)


def _with_time_limit(read, path: Path):
    """`read(path)` in a forked child process that is killed after READ_TIME_LIMIT_S (where fork
    exists: Linux, macOS; elsewhere called directly); its result comes back through a pipe, its
    NavinterpError is raised here."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        return read(path)
    ctx = mp.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_read_in_child, args=(read, path, send), daemon=True)
    child.start()
    send.close()
    try:
        if not receive.poll(READ_TIME_LIMIT_S):
            child.kill()
            raise FormatError(path, f"the HDF5 library did not finish reading the file within {READ_TIME_LIMIT_S:g} s "
                              "(a damaged file makes it loop without end)")
        try:
            kind, payload = receive.recv()
        except EOFError:  # the child died (a crash of the HDF5 library on a damaged file)
            raise FormatError(path, f"reading the file killed the HDF5 library (exit code {child.exitcode}); "
                              "the file is damaged") from None
    finally:
        receive.close()
        child.join(timeout=5.0)
    if kind == "format":
        raise FormatError(*payload)
    if kind == "error":
        raise NavinterpError(payload)
    return payload


def _read_in_child(read, path: Path, send) -> None:
    try:
        send.send(("ok", read(path)))
    except FormatError as e:
        send.send(("format", (e.path, e.reason, e.line, e.field)))
    except NavinterpError as e:
        send.send(("error", str(e)))
    except BaseException as e:  # anything else: the parent reports it in one line
        send.send(("error", f"{path}: {type(e).__name__}: {e}"))
    finally:
        send.close()


def _open_and_read(path: Path) -> tuple[dict, np.ndarray | None, dict[str, Any], list[str]]:
    import h5netcdf
    import h5py

    # the HDF5 file is opened here and closed here whatever happens (the long byte fuzz run ended
    # with 88 descriptors of damaged files still open: h5netcdf's constructor, failing on a damaged
    # file, leaves the one it opened to the garbage collector)
    try:
        h5 = h5py.File(path, "r")
    except (OSError, ValueError, KeyError, RuntimeError, TypeError) as e:
        raise FormatError(path, f"not a readable NetCDF-4 file ({e})") from None
    try:
        try:
            nc = h5netcdf.File(h5, "r")
        except (OSError, ValueError, KeyError, RuntimeError, TypeError, AttributeError) as e:
            raise FormatError(path, f"not a readable NetCDF-4 file ({e})") from None
        sensors, pos, meta, other = _variables(path, nc)
    except NavinterpError:
        raise
    except (OSError, ValueError, KeyError, RuntimeError, TypeError, IndexError, AttributeError) as e:
        # a damaged file: HDF5 reports a bad header, checksum or address from wherever it trips
        raise FormatError(path, f"damaged NetCDF-4/HDF5 file ({type(e).__name__}: {e})") from None
    finally:
        h5.close()
    return sensors, pos, meta, other


def _variables(path: Path, nc) -> tuple[dict, np.ndarray | None, dict[str, Any], list[str]]:
    """The sensor variables' (data, rate, unit, axes, frame), POS, the global attributes and the
    names of other sampled variables, read from an open file."""
    with nc:
        meta: dict[str, Any] = {k: _text(v) for k, v in nc.attrs.items() if not k.startswith("_")}
        found = {v: nc.variables[v] for v in SENSORS if v in nc.variables}
        other = sorted(v for v in nc.variables if v not in SENSORS and v != "POS"
                       and "sampling_rate" in nc.variables[v].attrs)
        if not found:
            raise FormatError(path, f"no sensor variable ({', '.join(SENSORS)}) in the file; variables: "
                              f"{', '.join(nc.variables) or 'none'}")
        sensors = {}
        for name, var in found.items():
            _, quantity, vector = SENSORS[name]
            data = np.asarray(var[...], dtype=float)
            if vector:
                if data.ndim != 2 or 3 not in data.shape:
                    raise FormatError(path, f"variable {name} has shape {data.shape}; expected (samples, 3)",
                                      field=name)
                if data.shape[1] != 3:
                    data = data.T
            else:
                data = data.reshape(-1)
            sensors[name] = (data, _rate(path, name, var.attrs), _unit(path, name, var.attrs, quantity),
                             _text(var.attrs.get("axes", "")).strip(), _text(var.attrs.get("frame", "")).strip())
        pos = np.asarray(nc.variables["POS"][...], dtype=float) if "POS" in nc.variables else None
    return sensors, pos, meta, other


def _dataset(path: Path, sensors: dict, pos: np.ndarray | None, meta: dict[str, Any], other: list[str],
             notes: list[str]) -> Dataset:
    vectors = [n for n in sensors if SENSORS[n][2]]
    base = max(vectors or sensors, key=lambda n: sensors[n][1])
    fs = sensors[base][1]
    n = len(sensors[base][0])
    if n == 0:
        raise FormatError(path, f"variable {base} (the time base: the fastest sensor) has no samples", field=base)
    t = np.arange(n) / fs
    channels: dict[str, Channel] = {}
    frames = {}
    converted: dict[str, list[str]] = {}
    for name, (data, rate, unit, axes, frame) in sensors.items():
        channel, quantity, vector = SENSORS[name]
        tk = np.arange(len(data)) / rate
        beyond = int(np.sum(tk > t[-1] + 0.5 / fs))
        if beyond:
            notes.append(f"{name}: {beyond} samples after the {base} sensor's last ({t[-1]:.6g} s) are not read")
        if vector:
            bad = np.flatnonzero(~np.isfinite(data).all(axis=1))
            if bad.size:
                raise FormatError(path, f"variable {name}: sample {int(bad[0])} is not finite ({bad.size} such)",
                                  field=name)
            if rate != fs:
                data = np.column_stack([np.interp(t, tk, data[:, j]) for j in range(3)])
                notes.append(f"{name} ({rate:g} Hz) interpolated linearly onto the {base} sensor's {fs:g} Hz")
            if axes:
                data = to_body(data, axes)
                converted.setdefault(axes.upper(), []).append(channel)
            else:
                notes.append(f"{name} has no `axes` attribute: its axes taken as forward-left-up")
            if frame:
                frames[channel] = frame
            channels[channel] = Channel(channel, to_si(data, unit, quantity), _si(quantity), ("x", "y", "z"))
        else:
            out = np.full(n, np.nan)
            k = np.round(tk * fs).astype(np.int64)
            ok = (k >= 0) & (k < n)
            out[k[ok]] = data[ok]
            if rate != fs:
                notes.append(f"{name} ({rate:g} Hz) placed on the nearest of the {fs:g} Hz samples, NaN between")
            channels[channel] = Channel(channel, to_si(out, unit, quantity), _si(quantity))
    for axes, chans in converted.items():
        note = conversion_note(axes, chans)
        if note:
            notes.append(note)
    for channel, frame in frames.items():
        if frame.lower() == "tag":
            notes.append(f"{channel}: frame 'tag' (the tag's axes, not the animal's): the travel axis is the tag's "
                         "x only if the tag sits aligned on the animal")
    if other:
        notes.append(f"variables not read (no navinterp channel for them): {', '.join(other)}")
    meta.update({"source": str(path), "format": "tagtools-nc", "time_base": f"sample k of {base} at k / {fs:g} Hz",
                 "frames": frames, "body_axes_converted_from": {c: a for a, cs in converted.items() for c in cs}})
    rec = Recording(t, channels, meta)
    notes += unit_warnings(rec)
    fixes = None
    if pos is not None:
        fixes = _fixes(path, pos, notes)
    return Dataset(recording=rec, fixes=fixes, notes=notes)


def _si(quantity: str) -> str:
    from ..units import UNITS

    return UNITS[quantity][0]


def _fixes(path: Path, pos: np.ndarray, notes: list[str]) -> Fixes | None:
    """POS rows (time s, latitude °, longitude °) → fixes in ENU about the first; rows with a
    non-finite or out-of-range value are dropped with a note naming them."""
    if pos.ndim != 2 or 3 not in pos.shape:
        raise FormatError(path, f"variable POS has shape {pos.shape}; expected (fixes, 3): time, latitude, longitude",
                          field="POS")
    if pos.shape[1] != 3:
        pos = pos.T
    ok = np.isfinite(pos).all(axis=1) & (np.abs(pos[:, 1]) <= 90) & (np.abs(pos[:, 2]) <= 180)
    if (~ok).any():
        rows = ", ".join(str(i) for i in np.flatnonzero(~ok)[:10])
        notes.append(f"POS: {int((~ok).sum())} rows with a non-finite or out-of-range value not used (rows {rows})")
    pos = pos[ok]
    if not len(pos):
        return None
    order = np.argsort(pos[:, 0], kind="stable")
    pos = pos[order]
    if np.any(np.diff(pos[:, 0]) <= 0):
        raise FormatError(path, "POS has two fixes at the same time", field="POS")
    origin = LocalFrame(float(pos[0, 1]), float(pos[0, 2]), 0.0)
    enu = origin.to_enu(pos[:, 1], pos[:, 2], np.zeros(len(pos)))
    enu[:, 2] = np.nan  # a surface GPS fix gives no useful height; the depth channel does
    notes.append(f"POS: {len(pos)} GPS fixes, ENU about the first (lat {origin.lat0:.6f}, lon {origin.lon0:.6f})")
    return Fixes(t=pos[:, 0], position=enu, geodetic_origin=origin, frame_name="ENU",
                 extra={"latitude": pos[:, 1], "longitude": pos[:, 2]}, metadata={"source": str(path)})
