"""Walkers: pedestrian dead reckoning between fixes, on the simulator's walker presets and on the
bundled real walks (issue 15).

    python benchmarks/bench_walkers.py                 # both suites
    python benchmarks/bench_walkers.py --cases sim --seeds 1

sim: 3 walkers × phone in the hand / swinging / in a pocket (navinterp.sim.presets `walker-*`),
5 min, a fix every 30 s, read back through the IMU CSV reader; horizontal error against the truth
at every sample (median, p90, worst), and the worst ratio of the error to the distance between the
two fixes around it (target: ≤ 3). ms-indoor: every other waypoint as a fix, the others scored
(bench_accuracy's split and `withheld_error`), the ratio against the distance between the kept
waypoints around each scored one (before the first or after the last kept one: not bounded, shown
as "(extrapolated)")."""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import navinterp
from bench_accuracy import BASELINE_SPEED, ms_indoor_splits, withheld_error
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets

METHODS = {"auto": {}, "pdr": {}, "pdr (gyro heading)": {"pdr_heading": "gyro"}, "gundog": BASELINE_SPEED["gundog"],
           "fit-tracks": BASELINE_SPEED["fit-tracks"], "straight-line": {}}


def fit(rec, fixes, m):
    sol = interpolate(rec, fixes, m.split(" (")[0], **METHODS[m])
    return sol, (sol.method if m == "auto" else m)


def chord(fixes, t):
    """The distance between the fixes around each time t (inf outside them)."""
    j = np.searchsorted(fixes.t, t, side="right")
    out = np.full(len(t), np.inf)
    inside = (j > 0) & (j < len(fixes))
    a, b = fixes.position[j[inside] - 1, :2], fixes.position[j[inside], :2]
    out[inside] = np.linalg.norm(b - a, axis=1)
    return out


def row(case, name, err, ratio):
    finite = ratio[np.isfinite(ratio)]
    print(f"| {case} | {name} | {np.median(err):.2f} | {np.percentile(err, 90):.2f} | {err.max():.2f} | "
          f"{finite.max() if finite.size else float('nan'):.2f} |")


def sim(seeds: int) -> None:
    print("| walker preset (seeds pooled) | method | median (m) | p90 (m) | worst (m) | worst error / fix spacing |")
    print("|---|---|---|---|---|---|")
    for name in (n for n in presets.PRESETS if n.startswith("walker-")):
        errs: dict[str, list] = {m: [] for m in METHODS}
        ratios: dict[str, list] = {m: [] for m in METHODS}
        chosen = []
        for seed in range(seeds):
            res = presets.run(presets.scenario(name), seed=seed)
            with tempfile.TemporaryDirectory() as d:
                presets.write(res, d)
                rec = navinterp.read(Path(d) / "imu.csv").recording
            fixes = res.fixes[0][1]
            spacing = chord(fixes, res.t)
            for m in METHODS:
                sol, label = fit(rec, fixes, m)
                if m == "auto":
                    chosen.append(label)
                e = np.hypot(*(sol.position[:, :2] - res.truth.p[:, :2]).T)
                errs[m].append(e)
                ratios[m].append(np.where(np.isfinite(spacing) & (spacing > 0), e / spacing, np.inf))
        for m in METHODS:
            label = f"auto → {', '.join(sorted(set(chosen)))}" if m == "auto" else m
            row(name, label, np.concatenate(errs[m]), np.concatenate(ratios[m]))


def ms_indoor() -> None:
    print("\n| ms-indoor walk | split | method | median (m) | p90 (m) | worst (m) | worst error / fix spacing |")
    print("|---|---|---|---|---|---|---|")
    for walk, split, recording, use, withheld in ms_indoor_splits():
        for m in METHODS:
            sol, label = fit(recording, use, m)
            e = withheld_error(sol, withheld)
            c = chord(use, withheld.t)
            r = np.where(np.isfinite(c), e / c, np.inf)
            outside = ~np.isfinite(r)
            tag = f" (extrapolated: {', '.join(f'{v:.1f} m' for v in e[outside])})" if outside.any() else ""
            row(f"{walk} | {split}", ("auto → " + label if m == "auto" else m) + tag, e, r)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--cases", nargs="*", default=["sim", "ms-indoor"])
    args = ap.parse_args()
    t0 = time.perf_counter()
    if "sim" in args.cases:
        sim(args.seeds)
    if "ms-indoor" in args.cases:
        ms_indoor()
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
