"""All the files of a Solution in one directory, and reading them back into a Solution.

`write_solution(solution, directory)` writes
- `path.csv`: `t[s],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],sigma_x[m],sigma_y[m],sigma_z[m]`
  (+ `qw[1],qx[1],qy[1],qz[1]` with attitude), `extrapolated`, `magnetic_disturbance` when flagged,
  in the fixes' frame (ENU metres);
- `path.parquet` with `parquet=True` (the same columns; faster for long paths);
- `residuals.csv`: each fix, the path at it and the residual fix − path (m);
- `calibration.json` and `calibration.toml`: the parameters (value, sigma, unit, source), the
  covariance, the notes and fit statistics;
- `path.geojson` and `path.gpx` when a geodetic origin is known (the fixes' or `origin`);
- `manifest.json` last: the files with their SHA-256 (`manifest`), which makes them one set.

`read_solution(directory)` gives back a Solution with the identical arrays and parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import NavinterpError
from ..estimate.solution import Solution
from ..model import LocalFrame
from .calibration import parameters_from_dict, read_calibration, write_calibration
from .geo import geodetic_origin, write_geojson, write_gpx
from .manifest import OutputSet, verify_set
from .path import read_path, read_residuals, write_path, write_residuals

# every file name write_solution may write, and the report `navinterp run --report` adds
SOLUTION_FILES = ("path.csv", "path.parquet", "residuals.csv", "calibration.json", "calibration.toml",
                  "path.geojson", "path.gpx", "report.html")


def write_solution(solution: Solution, directory: str | Path, origin: LocalFrame | None = None,
                   parquet: bool = False, *, inputs: Sequence[tuple[str, str | Path]] = (),
                   overwrite: bool = False) -> list[Path]:
    """Write the files listed in the module text into `directory` (created if needed) as one output
    set with its `manifest.json` (see `manifest`); returns the files' paths (not the manifest's).
    `inputs`: (role, path) of the input files, hashed into the manifest. A folder holding other
    files than a previous set needs `overwrite=True`."""
    out = OutputSet(directory, command="write_solution", inputs=inputs, names=SOLUTION_FILES, overwrite=overwrite)
    with out:
        return write_solution_files(solution, out, origin, parquet)


def write_solution_files(solution: Solution, out: OutputSet, origin: LocalFrame | None = None,
                         parquet: bool = False) -> list[Path]:
    """The files of `write_solution`, into an open output set."""
    files = [write_path(solution, out.file("path.csv"), origin)]
    if parquet:
        files.append(write_path(solution, out.file("path.parquet"), origin))
    files.append(write_residuals(solution, out.file("residuals.csv"), origin))
    files.append(write_calibration(solution, out.file("calibration.json")))
    files.append(write_calibration(solution, out.file("calibration.toml")))
    if geodetic_origin(solution, origin) is not None and solution.frame_name == "ENU":
        files.append(write_geojson(solution, out.file("path.geojson"), origin))
        files.append(write_gpx(solution, out.file("path.gpx"), origin))
    return files


def read_solution(directory: str | Path) -> Solution:
    """A Solution from the files `write_solution` wrote (path.parquet if there, else path.csv;
    residuals.csv; calibration.json, else calibration.toml), after checking that they form a complete
    output set (`manifest.verify_set`): an interrupted or altered set is a NavinterpError."""
    d = Path(directory)
    if not d.is_dir():
        raise NavinterpError(f"{d}: no such folder")
    verify_set(d)
    path_file = d / "path.parquet" if (d / "path.parquet").exists() else d / "path.csv"
    cal_file = d / "calibration.json" if (d / "calibration.json").exists() else d / "calibration.toml"
    for f in (path_file, d / "residuals.csv", cal_file):
        if not f.exists():
            raise NavinterpError(f"{d}: no {f.name}; expected the files navinterp's write_solution writes "
                                 "(path.csv, residuals.csv, calibration.json)")
    p = read_path(path_file)
    fixes, residuals, _ = read_residuals(d / "residuals.csv")
    if fixes.geodetic_origin is None and p.metadata.get("origin"):
        from .path import parse_origin

        fixes.geodetic_origin = parse_origin(p.metadata["origin"])
    cal = read_calibration(cal_file)
    cov = cal.get("covariance")
    metadata = dict(cal.get("fit", {}))
    if p.magnetic_disturbance is not None:
        metadata["magnetic_disturbance"] = p.magnetic_disturbance
    sol = Solution(
        method=p.metadata.get("method", cal.get("method", "unknown")),
        t=p.t, position=p.position, position_sigma=p.position_sigma, fixes=fixes, residuals=residuals,
        parameters=parameters_from_dict(cal), covariance=None if cov is None else np.array(cov, dtype=np.float64),
        parameter_names=tuple(cal.get("parameter_names", ())), velocity=p.velocity, attitude=p.attitude,
        frame_name=p.metadata.get("frame", "ENU"), notes=list(cal.get("notes", [])), metadata=metadata,
    )
    if not np.array_equal(sol.extrapolated, p.extrapolated):
        raise NavinterpError(f"{path_file}: the extrapolated column disagrees with the last fix time "
                             f"({sol.last_fix_time} s) of {d / 'residuals.csv'}; the files are not from one solution")
    return sol
