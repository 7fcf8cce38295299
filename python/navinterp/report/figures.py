"""PNG figures for papers (matplotlib, Agg backend, 300 dpi): the plan view with the fixes and the
1σ band, and the error over time against a reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..export.path import plan_axis_labels
from ..model import Reference
from ..solution import Solution
from .stats import error_statistics, reference_errors


def write_figures(solution: Solution, directory: str | Path, reference: Reference | None = None,
                  dpi: int = 300) -> list[Path]:
    """Write `plan.png` (and `error.png` with a reference) into `directory`; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    sol = solution
    out = []
    fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    p, s, ext = sol.position, sol.position_sigma, sol.extrapolated
    step = max(1, len(sol.t) // 400)
    for i in range(0, len(sol.t), step):  # the 1σ band: overlapping ellipses along the path
        if np.isfinite(p[i, :2]).all() and np.isfinite(s[i, :2]).all():
            ax.add_patch(Ellipse((p[i, 0], p[i, 1]), 2 * s[i, 0], 2 * s[i, 1], color="tab:blue", alpha=0.15, lw=0))
    if reference is not None and reference.position is not None:
        r = reference.position
        if len(reference) <= 200:
            ax.plot(r[:, 0], r[:, 1], "D", mfc="none", color="tab:green", label="reference points")
        else:
            ax.plot(r[:, 0], r[:, 1], ":", color="tab:green", lw=1.2, label="reference")
    ax.plot(p[~ext, 0], p[~ext, 1], "-", color="tab:blue", lw=1.5, label="path")
    if ext.any():
        j = np.flatnonzero(ext)
        j = np.concatenate([[j[0] - 1], j]) if j[0] > 0 else j
        ax.plot(p[j, 0], p[j, 1], "--", color="tab:red", lw=1.5, label="extrapolated")
    ax.plot(sol.fixes.position[:, 0], sol.fixes.position[:, 1], "kx", ms=8, mew=2, label="fixes")
    ax.fill([], [], color="tab:blue", alpha=0.15, label="1σ")
    ax.set_aspect("equal", adjustable="datalim")
    xlabel, ylabel = plan_axis_labels(sol.frame_name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{sol.method}, {sol.frame_name}")
    out.append(_finish(fig, ax, d / "plan.png", dpi))
    if reference is not None and reference.position is not None:
        e = reference_errors(sol, reference)
        st = error_statistics(e, sol)["all"]
        fig, ax = plt.subplots(figsize=(6, 3), layout="constrained")
        style = "o" if len(reference) <= 200 else "-"
        ax.plot(e.t, e.norm, style, color="k", lw=1, ms=4, label=f"|error| ({e.norm_axes})")
        if sol.extrapolated.any():
            ax.axvspan(sol.last_fix_time, sol.t[-1], color="tab:red", alpha=0.1, label="extrapolated")
        ax.plot(sol.fixes.t, np.zeros(len(sol.fixes)), "kx", label="fixes")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("error [m]")
        ax.set_title(f"RMS {st['rms']:.3g} m, median {st['median']:.3g} m, max {st['max']:.3g} m")
        out.append(_finish(fig, ax, d / "error.png", dpi))
    return out


def _finish(fig, ax, path: Path, dpi: int) -> Path:
    """Grid, legend, save as PNG, close: the same for every figure."""
    import matplotlib.pyplot as plt

    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    from ..export.atomic import atomic_write

    with atomic_write(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path
