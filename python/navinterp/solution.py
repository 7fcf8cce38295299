"""What every interpolation method returns: the path with its uncertainty, the calibration with
standard errors, and the residual at each fix."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .model import Fixes, LocalFrame


@dataclass(frozen=True)
class Parameter:
    """One estimated calibration parameter. `source` says what determined it: "fixes", "prior"
    (the fixes could not: the board description's nominal value, with its uncertainty) or
    "fixes+prior"; `information` is the share of the final information that came from the fixes."""

    name: str
    value: float
    sigma: float
    unit: str
    source: str
    prior_mean: float | None = None
    prior_sigma: float | None = None
    information: float = 1.0
    description: str = ""


@dataclass
class Solution:
    """A reconstructed path. Arrays are per recording sample: `position` (N, 3) m and `velocity`
    (N, 3) m/s in the fixes' frame (ENU unless `frame_name` says otherwise), `attitude` (N, 4)
    quaternion w x y z body → navigation frame where the method has one, `position_sigma` (N, 3)
    one-standard-deviation uncertainty (m). Columns a method does not estimate (e.g. z when no fix
    has a height) are NaN. `residuals` (n_fixes, 3) = fix − path at the fix times (NaN where the
    fix has no value on that axis). Samples after `last_fix_time` are extrapolated."""

    method: str
    t: np.ndarray
    position: np.ndarray
    position_sigma: np.ndarray
    fixes: Fixes
    residuals: np.ndarray
    parameters: dict[str, Parameter] = field(default_factory=dict)
    covariance: np.ndarray | None = None
    parameter_names: tuple[str, ...] = ()
    velocity: np.ndarray | None = None
    attitude: np.ndarray | None = None
    frame_name: str = "ENU"
    notes: list[str] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def last_fix_time(self) -> float:
        """Time of the last fix (s): beyond it the path is extrapolated."""
        return float(self.fixes.t[-1])

    @property
    def extrapolated(self) -> np.ndarray:
        """Mask of the samples after the last fix."""
        return self.t > self.last_fix_time

    def position_at(self, t: ArrayLike) -> np.ndarray:
        """The path linearly interpolated at times `t` (s, on the fixes' clock), NaN outside the
        recording. A method that estimated an IMU-to-fix clock offset (`metadata["time_offset_s"]`:
        a fix at time t belongs to IMU time t − offset) is read at t − offset."""
        t = np.atleast_1d(np.asarray(t, dtype=float)) - float(self.metadata.get("time_offset_s", 0.0))
        out = np.empty((len(t), 3))
        for a in range(3):
            out[:, a] = np.interp(t, self.t, self.position[:, a], left=np.nan, right=np.nan)
        return out

    def residual_rms(self) -> float:
        """Root mean square of the finite residuals at the fixes (m, every axis together)."""
        r = self.residuals[np.isfinite(self.residuals)]
        return float(np.sqrt(np.mean(r**2))) if r.size else float("nan")

    def summary(self) -> str:
        """A few lines for a person: method, fit at the fixes, parameters and where they came from."""
        lines = [f"method: {self.method}"]
        finite = self.residuals[np.isfinite(self.residuals)]
        worst = float(np.abs(finite).max()) if finite.size else float("nan")
        lines.append(f"fixes: {len(self.fixes)}, residual rms {self.residual_rms():.4g} m, max {worst:.4g} m")
        for p in self.parameters.values():
            src = p.source if p.source != "fixes+prior" else f"fixes+prior ({p.information:.0%} from fixes)"
            lines.append(f"  {p.name:10s} = {p.value:+.6g} ± {p.sigma:.3g} {p.unit}  [{src}]")
        lines.extend(f"note: {n}" for n in self.notes)
        return "\n".join(lines)

    def columns(self) -> dict[str, np.ndarray]:
        """The path as columns named as in path.csv, units in brackets: `t[s]`, `x[m]`, `y[m]`, `z[m]`,
        `vx[m/s]` …, `sigma_x[m]` … (1σ), `qw[1]` … (attitude body → navigation frame, when the
        method has one), `extrapolated` (1 after the last fix), `magnetic_disturbance` when flagged.
        Positions in m in the fixes' frame (`frame_name`, ENU unless it says otherwise)."""
        from .export.path import _path_columns

        return {c.header: c.values for c in _path_columns(self)}

    def to_pandas(self):
        """The path as a pandas DataFrame with the columns of `columns()` (pandas is not a dependency
        of navinterp: install it to use this)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Solution.to_pandas needs pandas (pip install pandas); Solution.columns() gives "
                              "the same columns as a dict of numpy arrays") from None
        cols = self.columns()
        cols["extrapolated"] = cols["extrapolated"].astype(bool)
        if "magnetic_disturbance" in cols:
            cols["magnetic_disturbance"] = cols["magnetic_disturbance"].astype(bool)
        return pd.DataFrame(cols)

    def write(self, directory, origin: LocalFrame | None = None, parquet: bool = False) -> list:
        """Write path.csv, residuals.csv, calibration.json and .toml (and path.geojson / .gpx when a
        geodetic origin is known: the fixes' own or `origin`) into `directory`, as `navinterp run`
        does (`navinterp.export.write_solution`); returns the paths written."""
        from .export import write_solution

        return write_solution(self, directory, origin=origin, parquet=parquet)
