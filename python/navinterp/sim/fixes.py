"""Known positions with the truth beside them: reference points at given times (start, end, a
point passed at a known time), and periodic GNSS-like fixes with noise and outages."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model import Fixes
from .trajectories import Trajectory


def reference_fixes(traj: Trajectory, times, sigma: float = 0.05) -> tuple[Fixes, np.ndarray]:
    """Exact truth positions at `times` (s), declared with std `sigma` (m; default 5 cm: a point
    marked on the floor and passed by hand). Returns the fixes and the truth (same here)."""
    t = np.asarray(times, dtype=np.float64)
    p = traj.state(t).p
    return Fixes(t=t, position=p, sigma=np.full_like(p, sigma), metadata={"kind": "reference"}), p


def gnss_fixes(traj: Trajectory, rng: np.random.Generator, period: float = 1.0, sigma: float = 2.5,
               outages=(), t0: float = 0.0, t1: float | None = None) -> tuple[Fixes, np.ndarray]:
    """Fixes every `period` s (default 1 s, a 1 Hz receiver) with white Gaussian noise of std
    `sigma` m per axis (default 2.5 m, open-sky single-frequency GNSS, assumed), none inside the
    `outages` [(start, end), …] s. Returns the noisy fixes and their true positions."""
    t1 = traj.duration if t1 is None else t1
    t = np.arange(t0, t1 + 1e-9, period)
    for a, b in outages:
        t = t[(t < a) | (t > b)]
    truth = traj.state(t).p
    noise = sigma * rng.standard_normal(truth.shape)
    return Fixes(t=t, position=truth + noise, sigma=np.full_like(truth, sigma),
                 metadata={"kind": "gnss", "outages": [list(o) for o in outages]}), truth


def write_fixes_csv(path: str | Path, fixes: Fixes) -> None:
    """The generic fixes CSV (`navinterp.export.write_fixes`: t[s], x/y/z[m], sigma_x/y/z[m])."""
    from ..export import write_fixes

    write_fixes(fixes, path)


def write_positions_csv(path: str | Path, t: np.ndarray, p: np.ndarray) -> None:
    from ..export.atomic import atomic_write

    with atomic_write(path) as tmp:
        np.savetxt(tmp, np.column_stack([t, p]), fmt="%.17g", delimiter=",", header="t[s],x[m],y[m],z[m]",
                   comments="")
