"""A simulated preset written to its files and read back as a user would (the board log at the
preset's rate, or imu.csv; the fixes file), and the horizontal error against its truth: shared by
the smoother's tests."""

from __future__ import annotations

import numpy as np

from navinterp.sim import presets


def read_back(name: str, seed: int, fixes_file: str = "fixes.csv"):
    """(simulation result, recording, fixes) of preset `name` at `seed`."""
    res = presets.run(presets.scenario(name), seed=seed)
    return (res, *presets.read_back(res, fixes_file))


def max_horizontal_error(sol, res) -> float:
    """The largest horizontal distance (m) between the solution and the truth over all samples."""
    return float(np.nanmax(np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)))
