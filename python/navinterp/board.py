"""Board descriptions: the constants that turn a board's raw ADC counts into SI values.

A board description is a TOML file (see `boards/thesis.toml`, the default). Every constant of the
thesis lives there under a name, so that a user with another board replaces the file, not code.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import FormatError, NavinterpError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

AXES = ("x", "y", "z")
BOARD_LOG_COLUMNS = 12  # fields per board-log line (the parser's COLUMNS)


@dataclass(frozen=True)
class VectorSensor:
    """A three-axis sensor: per-axis 1-based log columns, signs, zero levels (counts) and scale."""

    columns: tuple[int, int, int]
    signs: tuple[float, float, float]
    zero_counts: tuple[float, float, float]
    scale_si_per_count: float
    unit: str
    temperature_coefficient: float = 0.0
    sensor: str = ""
    # From a `[<sensor>.calibration]` table fitted in raw counts (navinterp calibrate): the 3×3
    # matrix applied to (counts − zero_counts) — the magnetometer's soft iron W (counts → counts),
    # or the accelerometer's K (counts → m/s², so it replaces scale_si_per_count).
    matrix: tuple[tuple[float, float, float], ...] | None = None
    matrix_includes_scale: bool = False

    def convert(self, counts: np.ndarray, temperature: tuple[int, float, float] | None = None) -> np.ndarray:
        """SI values (or calibrated counts), (N, 3) in the body axes x, y, z, from a board log's
        (N, K) uint16 count matrix: `sign * (M @ (counts * (1 + a_T (T - T_cal)) - zero)) * scale`
        in one pass in the Rust core. `temperature` = (1-based temperature column, a_T, T_cal) to
        compensate, or None."""
        from . import _core

        scale = np.asarray(self.signs) * (1.0 if self.matrix_includes_scale else self.scale_si_per_count)
        matrix = None if self.matrix is None else np.ascontiguousarray(self.matrix, dtype=np.float64)
        t_col, coef, t_cal = (None, 0.0, 0.0) if temperature is None else temperature
        return _core.convert_triad(np.ascontiguousarray(counts), [c - 1 for c in self.columns],
                                   list(self.zero_counts), scale.tolist(), matrix,
                                   None if t_col is None else t_col - 1, coef, t_cal)


@dataclass(frozen=True)
class TemperatureSensor:
    column: int
    ground_offset_v: float
    supply_v: float
    calibration_counts: float
    sensor: str = "AD22103"


@dataclass(frozen=True)
class BoardDescription:
    """A sensor board as its TOML description states it (`navinterp/boards/thesis.toml` is the
    thesis board's): the board log's columns (1-based), the ADC (`volts_per_count` V per count,
    counts 0..`adc_max`), the temperature sensor, each three-axis sensor's columns, signs, zero
    counts and SI scale per count (m/s², rad/s, µT) in the body axes x, y, z (`frame` says which
    way they point; `axes`, optional: their names, e.g. "FRU", converted to forward-left-up on
    reading, `readers.axes`), optionally the sample rate `rate_hz` (Hz) and extra columns."""

    name: str
    source: str
    n_columns: int
    volts_per_count: float
    adc_max: int
    temperature: TemperatureSensor | None
    sensors: dict[str, VectorSensor]
    extra_columns: dict[str, tuple[int, ...]] = field(default_factory=dict)
    rate_hz: float | None = None
    description: str = ""
    frame: str = ""
    axes: str = ""

    @classmethod
    def thesis(cls) -> BoardDescription:
        """The default: the thesis board."""
        ref = resources.files("navinterp") / "boards" / "thesis.toml"
        return cls.from_toml_text(ref.read_text(encoding="utf-8"), "navinterp/boards/thesis.toml")

    @classmethod
    def load(cls, path: str | Path | None) -> BoardDescription:
        """The board described by the TOML file `path` (None: the thesis board)."""
        if path is None:
            return cls.thesis()
        p = Path(path)
        from .readers.text import read_text

        text = read_text(p, "board description")
        return cls.from_toml_text(text, str(p))

    @classmethod
    def from_toml_text(cls, text: str, source: str) -> BoardDescription:
        """The board described by TOML `text`; `source` names it in errors (a path)."""
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise FormatError(source, f"not valid TOML: {e}") from e
        r = _Reader(doc, source)
        adc = r.table("adc")
        # the board-log parser reads 12-bit counts (0..FFF): an ADC of fewer bits fits, more do not
        bits = int(r.number(adc, "adc.bits", "integer", lo=1, hi=12))
        volts_per_count = r.number(adc, "adc.volts_per_count", "positive")
        adc_max = 2**bits - 1
        sensors: dict[str, VectorSensor] = {}
        for name in ("accelerometer", "gyroscope", "magnetometer"):
            if name in doc:
                sensors[name] = r.vector_sensor(name)
        temperature = None
        if "temperature" in doc:
            t = r.table("temperature")
            temperature = TemperatureSensor(
                column=int(r.number(t, "temperature.column", "integer", lo=1)),
                ground_offset_v=r.number(t, "temperature.ground_offset_v"),
                supply_v=r.number(t, "temperature.supply_v", "positive"),
                calibration_counts=r.number(t, "temperature.calibration_counts", lo=0, hi=adc_max),
                sensor=str(t.get("sensor", "AD22103")),
            )
        extra = {}
        for name, t in doc.items():
            if isinstance(t, dict) and name not in sensors and name not in ("adc", "temperature"):
                cols = t.get("columns")
                if not isinstance(cols, list) or not all(isinstance(c, int) for c in cols):
                    raise FormatError(source, f"[{name}] needs columns = [1-based integers]", field=f"{name}.columns")
                extra[name] = tuple(cols)
        used = [c for s in sensors.values() for c in s.columns] + [c for cs in extra.values() for c in cs]
        if temperature:
            used.append(temperature.column)
        if not used:
            raise FormatError(source, "describes no channels (tables [accelerometer], [gyroscope], "
                                      "[magnetometer], [temperature] or others with columns)")
        n_columns = int(r.number(doc, "columns", "integer", lo=1, hi=BOARD_LOG_COLUMNS) if "columns" in doc
                        else max(used))
        dup = sorted({c for c in used if used.count(c) > 1})
        if dup:
            raise FormatError(source, f"columns {dup} are assigned to more than one channel")
        bad = [c for c in used if not 1 <= c <= min(n_columns, BOARD_LOG_COLUMNS)]
        if bad:
            raise FormatError(source, f"columns {bad} are outside 1..{min(n_columns, BOARD_LOG_COLUMNS)} "
                                      f"(a board log has {BOARD_LOG_COLUMNS} columns)")
        rate = r.number(doc, "rate_hz", "positive", hi=1e6) if "rate_hz" in doc else None
        axes = str(doc.get("axes", "")).strip()
        if axes:
            from .readers.axes import axes_matrix

            try:
                axes_matrix(axes)
            except NavinterpError as e:
                raise FormatError(source, str(e), field="axes") from None
        return cls(
            name=str(doc.get("name", Path(source).stem)),
            source=source,
            n_columns=n_columns,
            volts_per_count=volts_per_count,
            adc_max=adc_max,
            temperature=temperature,
            sensors=sensors,
            extra_columns=extra,
            rate_hz=rate,
            description=str(doc.get("description", "")),
            frame=str(doc.get("frame", "")),
            axes=axes.upper(),
        )


class _Reader:
    """Typed access to a parsed TOML document with errors naming the file and key."""

    def __init__(self, doc: dict[str, Any], source: str):
        self.doc, self.source = doc, source

    def table(self, name: str) -> dict[str, Any]:
        t = self.doc.get(name)
        if not isinstance(t, dict):
            raise FormatError(self.source, f"missing table [{name}]", field=name)
        return t

    def number(self, t: dict[str, Any], key: str, check: str = "finite", lo: float | None = None,
               hi: float | None = None) -> float:
        """A number under `key`: finite (every constant of a board is), and per `check` "positive"
        (> 0), "nonzero", "integer" or "sign" (+1 or -1); within lo..hi where given."""
        v = t.get(key.split(".")[-1])
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise FormatError(self.source, f"{key} must be a number, got {v!r}", field=key)
        x = float(v)
        why = None
        if not math.isfinite(x):
            why = "must be finite"
        elif check == "positive" and not x > 0:
            why = "must be > 0"
        elif check == "nonzero" and x == 0:
            why = "must not be 0 (every count would read 0)"
        elif check == "integer" and x != int(x):
            why = "must be an integer"
        elif check == "sign" and x not in (1.0, -1.0):
            why = "must be 1 or -1"
        elif (lo is not None and x < lo) or (hi is not None and x > hi):
            why = f"must lie in {lo:g}..{hi:g}" if lo is not None and hi is not None else (
                f"must be >= {lo:g}" if lo is not None else f"must be <= {hi:g}")
        if why:
            raise FormatError(self.source, f"{key} = {v!r} {why}", field=key)
        return x

    def per_axis(self, t: dict[str, Any], name: str, key: str, default: float | None = None) -> tuple:
        v = t.get(key)
        if v is None and default is not None:
            return (default,) * 3
        if not isinstance(v, dict) or set(v) != set(AXES):
            raise FormatError(self.source, f"{name}.{key} must be a table {{ x = …, y = …, z = … }}",
                              field=f"{name}.{key}")
        check = {"columns": "integer", "signs": "sign"}.get(key, "finite")
        lo = 1 if key == "columns" else None
        return tuple(self.number(v, f"{name}.{key}.{a}", check, lo=lo) for a in AXES)

    def calibration_matrix(self, name: str, t: dict[str, Any]) -> tuple[tuple | None, bool]:
        """The matrix of a `[<name>.calibration]` table fitted in counts, if any."""
        cal = t.get("calibration")
        if not isinstance(cal, dict) or cal.get("unit") != "count":
            return None, False
        key = {"magnetometer": "soft_iron", "accelerometer": "matrix"}.get(name)
        m = cal.get(key) if key else None
        if m is None:
            return None, False
        a = np.asarray(m, dtype=float)
        if a.shape != (3, 3) or not np.all(np.isfinite(a)):
            raise FormatError(self.source, f"{name}.calibration.{key} must be a finite 3x3 matrix",
                              field=f"{name}.calibration.{key}")
        return tuple(map(tuple, a.tolist())), name == "accelerometer"

    def vector_sensor(self, name: str) -> VectorSensor:
        t = self.table(name)
        cols = self.per_axis(t, name, "columns")
        matrix, includes_scale = self.calibration_matrix(name, t)
        return VectorSensor(
            columns=(int(cols[0]), int(cols[1]), int(cols[2])),
            signs=self.per_axis(t, name, "signs", 1.0),
            zero_counts=self.per_axis(t, name, "zero_counts", 0.0),
            scale_si_per_count=self.number(t, f"{name}.scale_si_per_count", "nonzero"),
            unit=str(t.get("unit", "")),
            temperature_coefficient=(self.number(t, f"{name}.temperature_coefficient")
                                     if "temperature_coefficient" in t else 0.0),
            sensor=str(t.get("sensor", "")),
            matrix=matrix,
            matrix_includes_scale=includes_scale,
        )
