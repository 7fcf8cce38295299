"""Accuracy of the interpolation methods: simulated truth over many seeds, and real recordings.

    python benchmarks/bench_accuracy.py            # all cases, 20 seeds
    python benchmarks/bench_accuracy.py --seeds 5 --cases thesis-walk trolley-line
    python benchmarks/bench_accuracy.py --seeds 5 --cases stairs --methods smoother

Each simulated case runs the simulator (navinterp.sim presets), writes the log, reads it back through
the reader a user would use, fits each method with the preset's fixes, and scores the path against
the simulated truth: the maximum horizontal position error (m) over the recording, the median of it
over the seeds, and the largest residual at the fixes. free-strapdown is given the simulated
field's declination (3° E), as a user gives their site's. Real cases withhold reference positions and
score the path there. A method that refuses the data (too few fixes, say) is listed with its reason.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import navinterp
from navinterp.estimate.methods import METHODS, interpolate
from navinterp.sim import presets
from navinterp.sim.fixes import reference_fixes

DATASETS = Path(__file__).resolve().parents[2] / "shared" / "datasets"
# The dead-reckoning baselines need a speed: a walker's 1.2 m/s (assumed), as a biologist would give it.
BASELINE_SPEED = {"fit-tracks": {"speed_m_s": 1.2}, "gundog": {"speed_m_s": 1.2}}


def read_back(res, gnss: bool):
    """The simulation `res` written to its files and read back as a user would: the recording
    (board.log at the preset's rate, or imu.csv) and the fixes (gnss.csv when `gnss`, else fixes.csv)."""
    return presets.read_back(res, "gnss.csv" if gnss else "fixes.csv")


def simulate(name: str, seed: int, board: str | None = None, fix_every: float | None = None,
             stops: bool = False, gnss: bool = False):
    sc = presets.scenario(name, board=board)
    res = presets.run(sc, seed=seed)
    rec, fixes = read_back(res, gnss)
    if fix_every:
        times = np.arange(0.0, rec.t[-1], fix_every)
        fixes, _ = reference_fixes(sc.trajectory, np.append(times, rec.t[-1]))
    if stops:  # the trolley stops at its marks after the first: a user states v = 0 there
        velocity = np.full((len(fixes), 3), np.nan)
        velocity[1:] = 0.0
        fixes = replace(fixes, velocity=velocity)
    return res, rec, fixes


def score_sim(name, methods, seeds, board=None, fix_every=None, attitude_truth=False, stops=False, gnss=False,
              smoother_options=None):
    rows = {m: [] for m in methods}
    for seed in range(seeds):
        res, rec, fixes = simulate(name, seed, board, fix_every, stops, gnss)
        for m in methods:
            opts = {"attitude": res.truth.q} if (attitude_truth and m == "free-double") else {}
            opts.update(BASELINE_SPEED.get(m, {}))
            if m in ("free-strapdown", "smoother"):  # the simulated field's declination, as a user would give it
                opts["declination_deg"] = res.scenario.magnetometer.earth.declination_deg
            if m == "smoother" and smoother_options:
                opts.update(smoother_options)
            try:
                sol = interpolate(rec, fixes, m, **opts)
            except navinterp.NavinterpError as e:
                rows[m].append((np.nan, np.nan, str(e).split(";")[0][:90]))
                continue
            err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1)
            rows[m].append((float(np.nanmax(err)), float(np.nanmax(np.abs(sol.residuals))), ""))
    return rows


def print_rows(case: str, rows: dict, target: str) -> None:
    for m, r in rows.items():
        errs = np.array([x[0] for x in r])
        res = np.array([x[1] for x in r])
        why = next((x[2] for x in r if x[2]), "")
        if np.isnan(errs).all():
            print(f"| {case} | {m} | refused: {why} | | | | {target} |")
            continue
        print(f"| {case} | {m} | {np.nanmedian(errs):.3f} | {np.nanpercentile(errs, 90):.3f} | {np.nanmax(errs):.3f} | "
              f"{np.nanmax(res):.2g} | {target} |")


def withheld_error(sol, withheld) -> np.ndarray:
    return np.linalg.norm(sol.position_at(withheld.t)[:, :2] - withheld.position[:, :2], axis=1)


MS_INDOOR_WALKS = ("site1_F1_5dd9ef979191710006b57086.txt", "site1_F1_5dd9efa7c5b77e0006b17367.txt")


def ms_indoor_splits():
    """(walk id, split, recording, fixes used, fixes withheld) for both ms-indoor walks: every other
    waypoint (from the first inside the recording) as a fix, the others withheld; both splits."""
    for f in MS_INDOOR_WALKS:
        ds = navinterp.read(DATASETS / "ms-indoor-2.0" / f)
        fx = ds.fixes.select(ds.fixes.t >= ds.recording.t[0])
        for split in (0, 1):
            yield f[9:17], split, ds.recording, fx.select(slice(split, None, 2)), fx.select(slice(1 - split, None, 2))


def ms_indoor() -> None:
    """Every other waypoint as a fix, the others withheld; both splits of both walks."""
    print("\n| ms-indoor walk | split | method | median error at withheld waypoints (m) |")
    print("|---|---|---|---|")
    for walk, split, recording, use, withheld in ms_indoor_splits():
        for m in ["auto", *METHODS]:
            try:
                sol = interpolate(recording, use, m, **BASELINE_SPEED.get(m, {}))
                name = sol.method if m == "auto" else m
                print(f"| {walk} | {split} | {'auto → ' + name if m == 'auto' else m} | "
                      f"{np.median(withheld_error(sol, withheld)):.2f} |")
            except navinterp.NavinterpError as e:
                print(f"| {walk} | {split} | {m} | refused: {str(e)[:80]} |")


def gaitmap() -> None:
    """The gaitmap foot-mounted walk (2 × 20 m, out and back, 204.8 Hz, no magnetometer): the heel
    marker (mocap) as fixes at the start and end only, or at the start, the turn (the farthest
    point) and the end; scored against the marker over the whole walk. With the start and end at
    one spot nothing tells the heading, so a third row gives the smoother the foot's heading at the
    start from the mocap's heel → toe markers (the sensor's mounting yaw on the foot is unknown)."""
    print("\n| gaitmap foot | fixes | method | max error (m) | RMS (m) | % of distance |")
    print("|---|---|---|---|---|---|")
    for side, marker, toe in (("left_sensor", "L_FCC", "L_TOE"), ("right_sensor", "R_FCC", "R_TOE")):
        ds = navinterp.read(DATASETS / "gaitmap-example" / "imu_sample.csv", sensor=side)
        ref = ds.reference
        p = ref.metadata["markers"][marker]
        ok = np.flatnonzero(np.isfinite(p).all(axis=1))
        far = ok[np.argmax(np.linalg.norm(p[ok, :2] - p[ok[0], :2], axis=1))]
        distance = float(np.sum(np.linalg.norm(np.diff(p[ok, :2], axis=0), axis=1)))
        foot = np.nanmean(ref.metadata["markers"][toe][ok[:50], :2] - p[ok[:50], :2], axis=0)  # first 0.5 s, standing
        heading = float(np.degrees(np.arctan2(foot[1], foot[0])))
        for label, idx, told in (("start, end", [ok[0], ok[-1]], {}),
                                 (f"start, end; heading {heading:.0f}° (heel → toe)", [ok[0], ok[-1]],
                                  {"heading_deg": heading}),
                                 ("start, turn, end", [ok[0], far, ok[-1]], {})):
            fixes = ref.as_fixes(np.array(idx), sigma=0.02)
            fixes.position[:] = p[idx]
            for m in ("smoother",) if told else ("smoother", "parallel-double", "free-double", "straight-line"):
                try:
                    sol = interpolate(ds.recording, fixes, m, **told)
                except navinterp.NavinterpError as e:
                    print(f"| {side} | {label} | {m} | refused: {str(e)[:70]} | | |")
                    continue
                est = np.column_stack([np.interp(ref.t, sol.t, sol.position[:, k]) for k in range(2)])
                err = np.linalg.norm(est - p[:, :2], axis=1)
                print(f"| {side} | {label} | {m} | {np.nanmax(err):.2f} | {np.sqrt(np.nanmean(err ** 2)):.2f} | "
                      f"{100 * np.nanmax(err) / distance:.1f} |")


def furseal() -> None:
    """Leave each of the 6 GPS fixes inside the recording out in turn (fixes 0 and 5 are then
    extrapolation). The raw magnetometer is calibrated by the ellipsoid fit first; speed for the
    dead-reckoning baselines: 1.5 m/s (a typical fur seal transit speed, assumed)."""
    from navinterp.calibration.magnetometer import fit_ellipsoid

    ds = navinterp.read(DATASETS / "furseal-trackreconstruction" / "rawdata.csv")
    rec = ds.recording
    mag = rec["magnetometer"].data
    ok = np.all(np.isfinite(mag), axis=1)
    cal = fit_ellipsoid(mag[ok], "rawdata.csv")
    h = (mag - cal.hard_iron) @ np.asarray(cal.soft_iron).T
    rec.channels["magnetometer"] = replace(rec["magnetometer"], data=h, unit="uT")
    declination = 10.23  # ° east
    variants = {
        "straight-line": ("straight-line", {}),
        "fit-tracks (1.5 m/s)": ("fit-tracks", {"speed_m_s": 1.5, "declination_deg": declination}),
        "gundog (1.5 m/s)": ("gundog", {"speed_m_s": 1.5, "declination_deg": declination}),
        "parallel-heading (constant speed)": ("parallel-heading", {"declination_deg": declination}),
        "parallel-heading (constant speed, current)": ("parallel-heading", {"declination_deg": declination,
                                                                            "current": True}),
    }
    print("\n| fur seal: withheld fix | " + " | ".join(variants) + " |")
    print("|---|" + "---|" * len(variants))
    fx = ds.fixes
    for k in range(len(fx)):
        keep = np.ones(len(fx), bool)
        keep[k] = False
        row = []
        for method, opts in variants.values():
            try:
                sol = interpolate(rec, fx.select(keep), method, **opts)
                row.append(f"{withheld_error(sol, fx.select([k]))[0]:.0f}")
            except navinterp.NavinterpError as e:
                row.append(f"refused ({str(e)[:40]})")
        print(f"| {k} (t = {fx.t[k]:.0f} s) | " + " | ".join(row) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--cases", nargs="*", default=None)
    ap.add_argument("--methods", nargs="*", default=None, help="only these methods (default: all)")
    args = ap.parse_args()
    cases = {
        "thesis-walk": dict(name="thesis-walk", target="best <= 1.0 m"),
        "thesis-walk (true attitude)": dict(name="thesis-walk", attitude_truth=True, target="(attitude upper bound)"),
        "thesis-walk-mems": dict(name="thesis-walk-mems", target="best <= 0.3 m"),
        "trolley-line": dict(name="trolley-line", target="parallel-double <= 0.2 m"),
        "trolley-line (stops stated: v = 0 at the 20 s and end fixes)": dict(
            name="trolley-line", stops=True, target="parallel-double <= 0.2 m"),
    }
    for suite in ("circle", "rectangle", "figure-eight", "stairs"):
        cases[f"{suite} (MEMS, fix every 30 s)"] = dict(name=suite, board="mems", fix_every=30.0,
                                                       target="max <= 1 m")
    for suite in ("circle", "stairs"):  # the presets' own board (stairs: its 1.9 °C ramp)
        cases[f"{suite} (thesis board, fix every 30 s)"] = dict(name=suite, fix_every=30.0, target="smoother <= best")
    cases["car (1 Hz GNSS, 2.5 m, tunnel 30-60 s)"] = dict(name="car", gnss=True, target="smoother <= best")
    cases["rectangle (thesis board, 1 Hz GNSS, outage 40-70 s)"] = dict(name="rectangle", gnss=True,
                                                                        target="smoother <= best")
    cases["trolley (thesis board, corridor loop, fixes at the start and the end)"] = dict(
        name="trolley", target="smoother <= best")
    # what fit-tracks is given (the baselines' 1.2 m/s), and that it is a trolley (wheels: no sideways slip)
    cases["trolley (corridor loop, start and end fixes; smoother told 1.2 m/s and vehicle=on)"] = dict(
        name="trolley", smoother_options={"speed_m_s": 1.2, "vehicle": "on"}, target="smoother <= best")
    cases["foot (start and end fixes)"] = dict(name="foot", target="max <= 0.3 % of 72.6 m = 0.22 m")
    cases["free-path (start and end fixes)"] = dict(name="free-path", target="smoother <= best")
    t0 = time.perf_counter()
    print(f"methods: {', '.join(METHODS)}; {args.seeds} seeds")
    print("| case | method | median of max horizontal error (m) | p90 (m) | worst seed (m) | max residual at fixes "
          "(m) | target |")
    print("|---|---|---|---|---|---|---|")
    for case, spec in cases.items():
        if args.cases and spec["name"] not in args.cases and case not in args.cases:
            continue
        target = spec.pop("target")
        rows = score_sim(methods=args.methods or list(METHODS), seeds=args.seeds, **spec)
        print_rows(case, rows, target)
    if not args.cases or "ms-indoor" in args.cases:
        ms_indoor()
    if not args.cases or "gaitmap" in args.cases:
        gaitmap()
    if not args.cases or "furseal" in args.cases:
        furseal()
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
