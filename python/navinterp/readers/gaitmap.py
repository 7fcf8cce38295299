"""gaitmap example data (mad-lab-fau/gaitmap `example_data/`, MIT): foot-mounted IMUs on both feet.

`imu_sample.csv` / `imu_sample_not_rotated.csv`: a two-row header (row 1 sensor: left_sensor /
right_sensor; row 2 axis: acc_x .. gyr_z), a sample-index column, acc in m/s^2, gyro in deg/s,
204.8 Hz (the rate gaitmap documents; the file does not state it). `mocap_sample.csv` beside it:
markers L/R_TOE, L/R_FCC (heel), L/R_FM5, x y z in mm, 100 Hz, synchronised with the IMU start.
`stride_borders_sample.csv` / `stride_events_sample.csv`: per-foot stride borders and gait events
in IMU samples.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError, MalformedLinesError, NavinterpError
from ..model import Channel, Dataset, Recording, Reference
from ..units import to_si
from . import check_on_bad_line, head_text, register
from .generic_csv import increasing_time_bad_lines, parse_numeric_lines
from .text import read_text

IMU_RATE_HZ = 204.8
MOCAP_RATE_HZ = 100.0
_AXES = ("acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z")
_SENSORS = {"left_sensor": ("L", "left"), "right_sensor": ("R", "right")}


def _sniff(path: Path) -> bool:
    lines = head_text(path, 2048).splitlines()
    return (len(lines) >= 2 and lines[0].startswith("sensor,") and lines[1].startswith("axis,")
            and "acc_x" in lines[1])


def _two_row_table(path: Path, on_bad_line: str) -> tuple[list[tuple[str, str]], np.ndarray, list]:
    """A CSV with two header rows and a leading index column: (group, axis) per column, the rows."""
    lines = read_text(path, "text").splitlines()
    if len(lines) < 3:
        raise FormatError(path, "expected two header rows and data rows")
    top, second = next(csv.reader([lines[0]])), next(csv.reader([lines[1]]))
    if len(top) != len(second):
        raise FormatError(path, f"the two header rows have {len(top)} and {len(second)} columns", line=2)
    names = ["index"] + [f"{a}.{b}" for a, b in zip(top[1:], second[1:], strict=True)]
    table = parse_numeric_lines(lines[2:], 3, names, required=names)
    keep, back = increasing_time_bad_lines(table.data[:, 0], table.line_numbers, "index", "samples")
    bad = sorted(table.bad_lines + back, key=lambda b: b.line)
    if bad and on_bad_line == "strict":
        raise MalformedLinesError(path, bad, hint="; use on_bad_line='skip' to drop and report them")
    return list(zip(top[1:], second[1:], strict=True)), table.data[keep], bad


def _markers(path: Path, on_bad_line: str) -> tuple[np.ndarray, dict[str, np.ndarray], list]:
    cols, data, bad = _two_row_table(path, on_bad_line)
    markers: dict[str, dict[str, int]] = {}
    for j, (name, axis) in enumerate(cols):
        markers.setdefault(name, {})[axis] = j + 1
    out = {}
    for name, axes in markers.items():
        if set(axes) != {"x", "y", "z"}:
            raise FormatError(path, f"marker {name!r} has axes {sorted(axes)}, expected x, y, z", line=2)
        out[name] = to_si(data[:, [axes["x"], axes["y"], axes["z"]]], "mm", "length")
    return data[:, 0] / MOCAP_RATE_HZ, out, bad


def _strides(path: Path, foot: str) -> dict[str, np.ndarray] | None:
    """This foot's rows of a stride table (columns as in the file, positions in IMU samples)."""
    if not path.is_file():
        return None
    rows = list(csv.DictReader(io.StringIO(read_text(path, "text"), newline="")))
    mine = [r for r in rows if r.get("foot") == foot]
    out: dict[str, np.ndarray] = {}
    for key in (rows[0].keys() if rows else []):
        if key == "foot":
            continue
        try:
            out[key] = np.array([float(r[key]) for r in mine])
        except (TypeError, ValueError):
            raise FormatError(path, f"column {key!r} is not numeric", field=key) from None
    return out


@register("gaitmap-example", "gaitmap example foot IMU CSV (two-row header, both feet; 204.8 Hz)", _sniff)
def read_gaitmap(path: str | Path, *, sensor: str = "left_sensor", on_bad_line: str = "strict",
                 rate: float | None = None) -> Dataset:
    """Read one foot's IMU (`sensor` "left_sensor" or "right_sensor") with gyro converted to rad/s.
    The Reference is that foot's heel marker (FCC, m, lab frame) from `mocap_sample.csv` beside the
    file; all markers are in `reference.metadata["markers"]`, stride borders/events in the metadata."""
    path = Path(path)
    check_on_bad_line(on_bad_line)
    if sensor not in _SENSORS:
        raise NavinterpError(f"{path}: sensor must be one of {', '.join(_SENSORS)}, got {sensor!r}")
    rate = IMU_RATE_HZ if rate is None else float(rate)
    cols, data, bad = _two_row_table(path, on_bad_line)
    idx = {}
    for j, key in enumerate(cols):
        if key in idx:
            raise FormatError(path, f"column {key[0]}/{key[1]} appears twice", line=2)
        idx[key] = j + 1
    missing = [a for a in _AXES if (sensor, a) not in idx]
    if missing:
        raise FormatError(path, f"sensor {sensor!r} lacks columns {', '.join(missing)}", line=2)
    if not len(data):
        raise FormatError(path, "no valid data lines")
    t = data[:, 0] / rate
    acc = data[:, [idx[(sensor, a)] for a in _AXES[:3]]]
    gyr = to_si(data[:, [idx[(sensor, a)] for a in _AXES[3:]]], "deg/s", "angular_rate")
    channels = {
        "accelerometer": Channel("accelerometer", acc, "m/s^2", ("x", "y", "z")),
        "gyroscope": Channel("gyroscope", gyr, "rad/s", ("x", "y", "z")),
    }
    letter, foot = _SENSORS[sensor]
    meta: dict[str, Any] = {
        "source": str(path), "format": "gaitmap-example", "sensor": sensor,
        "axes": "raw sensor axes" if "not_rotated" in path.name else "gaitmap foot sensor frame",
        "time_base": f"t = sample index / {rate:g} Hz", "bad_lines": bad, "n_bad_lines": len(bad),
    }
    for name in ("stride_borders", "stride_events"):
        s = _strides(path.with_name(f"{name}_sample.csv"), foot)
        if s is not None:
            meta[name] = s
            meta[f"{name}_unit"] = f"IMU samples ({rate:g} Hz)"
    ref = None
    mocap = path.with_name("mocap_sample.csv")
    notes = [str(b) for b in bad[:10]]
    if mocap.is_file():
        tm, markers, mbad = _markers(mocap, on_bad_line)
        heel = f"{letter}_FCC"
        if heel not in markers:
            raise FormatError(mocap, f"marker {heel!r} (heel) is missing; markers are {', '.join(markers)}")
        ref = Reference(t=tm, position=markers[heel], frame_name="mocap lab frame",
                        metadata={"source": str(mocap), "marker": heel, "markers": markers,
                                  "rate_hz": MOCAP_RATE_HZ, "bad_lines": mbad, "n_bad_lines": len(mbad)})
        notes += [f"mocap {b}" for b in mbad[:10]]
    return Dataset(recording=Recording(t, channels, meta), reference=ref, notes=notes)
