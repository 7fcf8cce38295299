"""GNSS outages bridged by the `smoother` method on the rtklib recordings (data navinterp did not
make): the epochs of one window of L seconds are removed per run (windows starting 60, 120, … s
after the first epoch, each ending at least 5 s before the last), and the path is scored at the
removed epochs against the full RTK solution: the maximum horizontal error per window, then the
median, p90 and worst over the windows, for the smoothed and the forward (real-time) solution.

    python benchmarks/bench_gnss_outages.py [--recording drive_0708|walk_0827] [--lengths 15,30,60]
        [--first 60 --spacing 60] [--option NAME=VALUE]

(`--option time_offset_state=true`: the clock offset as an error state; the offset column then
gives the median over the windows of its smoothed estimate ± its σ.)
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

import navinterp
from navinterp.estimate.methods import interpolate

DATASETS = Path(os.environ.get("NAVINTERP_DATASETS", Path(__file__).resolve().parents[2] / "shared" / "datasets"))
FILES = {"drive_0708": ("imu_1934.csv", "gnss_1934_sf.pos"), "walk_0827": ("imu_1730.csv", "gnss_1730_sf.pos")}


def windows(fix_t: np.ndarray, length: float, t_end: float, first: float = 60.0,
            spacing: float = 60.0) -> list[tuple[float, float]]:
    """Outage windows of `length` s starting `first`, `first` + `spacing`, … s after the first
    epoch, each ending at least 5 s before the last epoch and inside the recording."""
    out = []
    start = fix_t[0] + first
    while start + length <= fix_t[-1] - 5.0 and start + length <= t_end:
        out.append((start, start + length))
        start += spacing
    return out


def run(name: str, lengths: list[float], options: dict, first: float = 60.0, spacing: float = 60.0) -> list[dict]:
    imu, pos = FILES[name]
    folder = DATASETS / "rtklib-gnss-imu" / name
    ds = navinterp.read(folder / imu)
    rec = ds.recording
    full = navinterp.read_fixes(folder / pos, recording=rec)
    full = full.select((full.t >= rec.t[0]) & (full.t <= rec.t[-1]))
    rows = []
    for length in lengths:
        errs_s, errs_f, offsets, offset_sigmas, secs, z = [], [], [], [], [], []
        for a, b in windows(full.t, length, rec.t[-1], first, spacing):
            gone = (full.t > a) & (full.t < b)
            t0 = time.perf_counter()
            sol = interpolate(rec, full.select(~gone), "smoother", **options)
            secs.append(time.perf_counter() - t0)
            at = full.t[gone] - sol.metadata["time_offset_s"]
            for key, errs in (("position", errs_s), ("forward_position", errs_f)):
                p = sol.position if key == "position" else sol.metadata["forward_position"]
                est = np.column_stack([np.interp(at, sol.t, p[:, i]) for i in range(2)])
                errs.append(float(np.max(np.linalg.norm(est - full.position[gone, :2], axis=1))))
            offsets.append(sol.metadata["time_offset_s"])
            offset_sigmas.append(sol.metadata.get("time_offset_sigma_s", np.nan))
            # the smoothed σ against the error at the removed epochs, per horizontal axis
            sig = np.column_stack([np.interp(at, sol.t, sol.position_sigma[:, i]) for i in range(2)])
            est = np.column_stack([np.interp(at, sol.t, sol.position[:, i]) for i in range(2)])
            z.append(((est - full.position[gone, :2]) / sig).ravel())
        s, f = np.array(errs_s), np.array(errs_f)
        rows.append({"recording": name, "L": length, "windows": len(s),
                     "smoothed": (np.median(s), np.percentile(s, 90), s.max()),
                     "forward": (np.median(f), np.percentile(f, 90), f.max()),
                     "offset_ms": 1000 * np.median(offsets), "offset_sigma_ms": 1000 * np.median(offset_sigmas),
                     "offset_range_ms": (1000 * np.min(offsets), 1000 * np.max(offsets)), "fit_s": np.median(secs),
                     "within3": float(np.mean(np.abs(np.concatenate(z)) < 3.0)),
                     "nees": float(np.mean(np.concatenate(z) ** 2)),
                     "rate": len(rec) / np.median(secs)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--recording", default="drive_0708", choices=sorted(FILES))
    ap.add_argument("--lengths", default=None)
    ap.add_argument("--option", action="append", default=[], help="NAME=VALUE (float or text)")
    ap.add_argument("--first", type=float, default=60.0, help="first window's start after the first epoch (s)")
    ap.add_argument("--spacing", type=float, default=60.0, help="between the windows' starts (s)")
    a = ap.parse_args()
    lengths = [float(x) for x in (a.lengths or ("15,30,60" if a.recording == "drive_0708" else "15,30")).split(",")]
    options = {}
    for kv in a.option:
        k, v = kv.split("=", 1)
        if v.lower() in ("true", "false"):
            options[k] = v.lower() == "true"
            continue
        try:
            options[k] = float(v)
        except ValueError:
            options[k] = v
    print(f"{a.recording}: max horizontal error at the removed epochs per window (m), median / p90 / worst")
    print("| L (s) | windows | smoothed | forward | clock offset (ms) | fit (s) | samples/s | smoothed σ: within 3σ, "
          "NEES per axis |")
    print("|---|---|---|---|---|---|---|---|")
    for r in run(a.recording, lengths, options, a.first, a.spacing):
        s, f = r["smoothed"], r["forward"]
        lo, hi = r["offset_range_ms"]
        offset = f"{r['offset_ms']:+.0f}" if not np.isfinite(r["offset_sigma_ms"]) else (
            f"{r['offset_ms']:+.1f} ± {r['offset_sigma_ms']:.1f} ({lo:+.0f}…{hi:+.0f})")
        print(f"| {r['L']:.0f} | {r['windows']} | {s[0]:.2f} / {s[1]:.2f} / {s[2]:.2f} | {f[0]:.2f} / {f[1]:.2f} / "
              f"{f[2]:.2f} | {offset} | {r['fit_s']:.2f} | {r['rate'] / 1e6:.2f} M | "
              f"{100 * r['within3']:.0f} %, {r['nees']:.1f} |")


if __name__ == "__main__":
    main()
