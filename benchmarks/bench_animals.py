"""Animal tags: each GPS fix inside the recording withheld in turn, the error of each method there
(m, horizontal), against fit-tracks with a constant speed (the biologists' yardstick; target: the
best method ≤ 0.7 × its error at the interior fixes).

    python benchmarks/bench_animals.py                 # fur seal and 5 seeds of the whale dive
    python benchmarks/bench_animals.py --seeds 1 --cases whale-dive [--auto]

- fur seal (shared/datasets/furseal-trackreconstruction, 6 GPS fixes inside 2.3 h): the sensors on
  forward-left-up as the reader gives them (magnetometer FRD, accelerometer BRU as logged; see
  navinterp/readers/furseal.py), the raw magnetometer calibrated by the ellipsoid fit, the raw
  accelerometer (about g in m/s² already) taken as m/s² for the pitch, declination 10.23° (the
  dataset's README); scored against the withheld GPS fix itself. Fixes 0 and 5 are extrapolation,
  the interior ones 1–4 count for the target.
- whale-dive (navinterp.sim.presets.ANIMAL_PRESETS): 2 h, acc + mag 5 Hz, depth 1 Hz, a fix every
  60 s at the surface (σ 5 m); scored against the simulated truth at the withheld fix's time.

Every variant is what `navinterp run --method M [--speed V] [--declination D]` runs (the depth-rate
variant is the option speed_channel="depth-rate" of the Python API).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

import navinterp
from navinterp.estimate.methods import interpolate
from navinterp.sim.presets import ANIMAL_PRESETS

DATASETS = Path(__file__).resolve().parents[2] / "shared" / "datasets"


def variants(declination: float, speed: float) -> dict[str, tuple[str, dict]]:
    d = {"declination_deg": declination}
    return {
        "straight-line": ("straight-line", {}),
        f"fit-tracks ({speed:g} m/s)": ("fit-tracks", {**d, "speed_m_s": speed}),
        "fit-tracks (depth-rate speed)": ("fit-tracks", {**d, "speed_channel": "depth-rate"}),
        "gundog (depth-rate speed)": ("gundog", {**d, "speed_channel": "depth-rate"}),
        "parallel-heading (speed per segment)": ("parallel-heading", {**d, "speed": "segments"}),
        # one speed and one heading offset for the whole recording: auto's plain "parallel-heading" candidate
        "parallel-heading (one speed)": ("parallel-heading", d),
        "auto": ("auto", {**d, "speed_m_s": speed}),
    }


def withheld(rec, fixes, truth_at, methods) -> dict[str, np.ndarray]:
    """Error (m) of each variant at each interior fix withheld in turn (NaN where it refused)."""
    out = {}
    for label, (method, opts) in methods.items():
        errs = []
        for k in range(1, len(fixes) - 1):
            keep = np.ones(len(fixes), bool)
            keep[k] = False
            try:
                sol = interpolate(rec, fixes.select(keep), method, **opts)
                errs.append(float(np.hypot(*(sol.position_at([fixes.t[k]])[0, :2] - truth_at(k)))))
            except navinterp.NavinterpError as e:
                print(f"  {label}: refused with fix {k} withheld: {' '.join(str(e).split())[:120]}")
                errs.append(np.nan)
        out[label] = np.array(errs)
    return out


def table(title: str, errs: dict[str, np.ndarray], yardstick: str) -> None:
    ref = errs[yardstick]
    print(f"\n{title}\n\n| method | median | p90 | worst | median ratio to {yardstick} |")
    print("|---|---|---|---|---|")
    for label, e in errs.items():
        ok = np.isfinite(e)
        if not ok.any():
            print(f"| {label} | refused | | | |")
            continue
        ratio = np.nanmedian(e / ref)
        print(f"| {label} | {np.median(e[ok]):.1f} | {np.percentile(e[ok], 90):.1f} | {e[ok].max():.1f} | "
              f"{ratio:.2f} |")


def furseal() -> None:
    from navinterp.calibration.magnetometer import fit_ellipsoid

    ds = navinterp.read(DATASETS / "furseal-trackreconstruction" / "rawdata.csv")
    rec = ds.recording
    raw = rec["magnetometer"].data
    cal = fit_ellipsoid(raw, "rawdata.csv magnetometer")
    calibrated = (raw - cal.hard_iron) @ np.asarray(cal.soft_iron).T
    rec.channels["magnetometer"] = replace(rec["magnetometer"], data=calibrated, unit="uT")
    # the "raw" accelerometer reads about g in m/s² (median |a| printed): taken as m/s², for the pitch
    acc = rec["accelerometer"].data
    print(f"fur seal accelerometer: median |a| = {np.median(np.linalg.norm(acc, axis=1)):.2f} (raw units)")
    rec.channels["accelerometer"] = replace(rec["accelerometer"], unit="m/s^2")
    fx = ds.fixes
    methods = variants(10.23, 1.5)
    errs = withheld(rec, fx, lambda k: fx.position[k, :2], methods)
    for label, e in errs.items():
        print(f"  fur seal {label}: per interior fix " + ", ".join(f"{v:.0f}" for v in e))
    table("Fur seal: interior fixes 1–4 withheld in turn (m, against the GPS fix)", errs, "fit-tracks (1.5 m/s)")


def whale(seeds: int, auto: bool) -> None:
    merged: dict[str, list[float]] = {}
    for seed in range(seeds):
        sim = ANIMAL_PRESETS["whale-dive"](seed)
        methods = variants(sim.declination_deg, 1.5)
        if not auto:  # its cross-validation refits every candidate 10 times per withheld fix: slow here
            del methods["auto"]
        errs = withheld(sim.recording, sim.fixes,
                        lambda k, s=sim: s.truth_p[np.searchsorted(s.recording.t, s.fixes.t[k]), :2], methods)
        print(f"  whale-dive seed {seed}: {len(sim.fixes)} fixes; " + "; ".join(
            f"{k} median {np.median(v):.1f}" for k, v in errs.items()), flush=True)
        for label, e in errs.items():
            merged.setdefault(label, []).extend(e.tolist())
    table(f"whale-dive, {seeds} seeds, every interior fix withheld in turn (m, against the truth)",
          {k: np.array(v) for k, v in merged.items()}, "fit-tracks (1.5 m/s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--cases", nargs="*", default=["furseal", "whale-dive"])
    ap.add_argument("--auto", action="store_true", help="also auto on the whale dive (slow: its cross-validation)")
    args = ap.parse_args()
    if "furseal" in args.cases:
        furseal()
    if "whale-dive" in args.cases:
        whale(args.seeds, args.auto)


if __name__ == "__main__":
    main()
