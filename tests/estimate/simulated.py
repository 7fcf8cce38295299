"""A simulated preset written to its files and read back as a user would (the board log at the
preset's rate, or imu.csv; the fixes file, or exact fixes from the truth every so many seconds), and
the horizontal error of a solution against the truth: shared by the estimate tests."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from navinterp.sim import presets
from navinterp.sim.fixes import reference_fixes


def read_back(preset: str | presets.Scenario, seed: int, fixes_file: str = "fixes.csv"):
    """(simulation result, recording, fixes) of `preset` (a preset's name, or a scenario) at `seed`,
    the fixes read back from `fixes_file` (fixes.csv or gnss.csv)."""
    sc = presets.scenario(preset) if isinstance(preset, str) else preset
    res = presets.run(sc, seed=seed)
    return (res, *presets.read_back(res, fixes_file))


def fixes_every(sc: presets.Scenario, t_end: float, every_s: float, **options):
    """Exact fixes of the scenario's truth at 0, `every_s`, 2·`every_s`, … s and at `t_end`
    (`options`: reference_fixes', e.g. the σ they state): (fixes, true positions)."""
    return reference_fixes(sc.trajectory, np.append(np.arange(0.0, t_end, every_s), t_end), **options)


def read_back_fixed_every(preset: str | presets.Scenario, seed: int, every_s: float):
    """`read_back`, the fixes instead exact ones every `every_s` s and at the recording's end (σ 5 cm)."""
    res, rec, _ = read_back(preset, seed)
    return res, rec, fixes_every(res.scenario, rec.t[-1], every_s)[0]


def mems(name: str, seed: int, every_s: float, **fields):
    """`read_back_fixed_every` of preset `name` with the MEMS board (read back from its imu.csv) and
    the scenario `fields` given replaced (e.g. gyroscope=…)."""
    return read_back_fixed_every(replace(presets.scenario(name, board="mems"), **fields), seed, every_s)


def max_horizontal_error(sol, truth: presets.SimResult | np.ndarray, mask=None, *, skip_nan: bool = True) -> float:
    """The largest horizontal distance (m) between the solution and the truth (a simulation result,
    or true positions (n, 3)) over all samples, or those `mask` selects. `skip_nan`: samples whose
    distance is NaN are passed over; without it one NaN makes the result NaN (failing any bound)."""
    p = truth.truth.p if isinstance(truth, presets.SimResult) else truth
    err = np.linalg.norm((sol.position - p)[:, :2], axis=1)
    if mask is not None:
        err = err[mask]
    return float(np.nanmax(err) if skip_nan else np.max(err))


def max_horizontal_error_at(sol, t, truth_xy, path: str = "position") -> float:
    """The largest horizontal distance (m) at times `t` between the path (`sol.position`, or the
    `sol.metadata[path]` of that name, e.g. forward_position), interpolated linearly, and
    `truth_xy` (n, 2)."""
    p = sol.position if path == "position" else sol.metadata[path]
    est = np.column_stack([np.interp(t, sol.t, p[:, i]) for i in range(2)])
    return float(np.max(np.linalg.norm(est - truth_xy, axis=1)))
