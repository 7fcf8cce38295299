"""Attitude on the BROAD benchmark: navinterp (real time and offline) against VQF, offline VQF,
Fusion (imufusion) and ahrs (Madgwick, EKF), side by side in one run.

    python benchmarks/bench_attitude.py                    # all estimators, table on stdout
    python benchmarks/bench_attitude.py --skip-slow        # without ahrs's Madgwick (a Python loop)
    python benchmarks/bench_attitude.py --write-readme     # also replace the table in benchmarks/README.md

Metric (Laidig et al., "BROAD — A Benchmark for Robust Inertial Orientation Estimation", Data
6(7):72, 2021, and its example code `calculateRMSE`): per sample the total rotation angle of
q_est ⊗ q_opt⁻¹ (both sensor → ENU), RMS over the trial's `movement` samples, NaN (occluded)
reference samples left out. No heading or frame alignment is applied: the published `opt_quat`
is already expressed in the IMU's frame and in an ENU frame whose north is magnetic north (the
paper's data preparation aligned the optical and inertial frames), which is also why the paper's
own scores use none. Groups are the trials' groups in `trials.json` (`undisturbed`, `disturbed`;
the disturbed trials here are a tapped board and two magnetic disturbances).

Every estimator gets the same arrays: gyro (rad/s), accelerometer (m/s²), magnetometer (µT) at
285.714 Hz, each with its default parameters (Fusion: its README's example settings). Frames: VQF
and imufusion (ENU convention) output sensor → ENU; ahrs's Madgwick outputs sensor → NWU (x toward
magnetic north, z up), turned into ENU by a fixed 90° yaw (checked: 1.7° on trial 02, 91° without).
ahrs's EKF is not in the table: neither of its frames ('ENU', 'NED', with the NED → ENU turn,
conjugated or not) came within 20° of the reference on trial 02 with its default magnetic
reference, so its output convention could not be matched fairly. Samples/s = samples / wall time of the
estimator call on arrays already in memory (for navinterp: `orient` on the Recording, so the
disturbance detection and still-period handling are included); best of `--repeat` runs for the
fast ones, one run for the Python-loop peers.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BROAD = ROOT.parent / "shared" / "datasets" / "broad"
MARK_BEGIN = "<!-- bench_attitude:begin -->"
MARK_END = "<!-- bench_attitude:end -->"


def total_rmse_deg(q_est: np.ndarray, q_ref: np.ndarray, movement: np.ndarray) -> float:
    """BROAD's total error: RMS over `movement` of the angle of q_est ⊗ q_ref⁻¹ (degrees)."""
    q_est = q_est / np.linalg.norm(q_est, axis=1)[:, None]
    q_ref = q_ref / np.linalg.norm(q_ref, axis=1)[:, None]
    # scalar part of q_est ⊗ conj(q_ref) = the 4-D dot product
    w = np.abs(np.sum(q_est * q_ref, axis=1))
    angle = 2.0 * np.arccos(np.clip(w, 0.0, 1.0))
    a = angle[movement]
    return float(np.degrees(np.sqrt(np.nanmean(a * a))))


def _yaw90(q: np.ndarray) -> np.ndarray:
    """NWU (x north, y west, z up) → ENU: rotate the navigation frame by +90° about up."""
    c = np.sqrt(0.5)
    r = np.array([c, 0.0, 0.0, c])  # +90° about z: only w and z are non-zero
    w1, z1 = r[0], r[3]
    w2, x2, y2, z2 = q.T
    return np.column_stack([w1 * w2 - z1 * z2, w1 * x2 - z1 * y2, w1 * y2 + z1 * x2, w1 * z2 + z1 * w2])


def load(path: Path):
    import navinterp

    ds = navinterp.read(path)
    rec = ds.recording
    t = rec.t
    arrays = {k: np.ascontiguousarray(rec[c].data, dtype=np.float64)
              for k, c in (("gyr", "gyroscope"), ("acc", "accelerometer"), ("mag", "magnetometer"))}
    movement = rec["movement"].data > 0.5
    groups = rec.metadata.get("groups") or []
    group = "disturbed" if "disturbed" in groups else "undisturbed"
    return ds, t, arrays, movement, group


def timed(fn, repeat: int):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def estimators(skip_slow: bool):
    """name → (function(ds, t, arrays) → q (N, 4) sensor → ENU, fast?)."""
    from navinterp.attitude import orient

    def nav_rt(ds, t, a):
        return orient(ds.recording).q

    def nav_off(ds, t, a):
        return orient(ds.recording, smooth=True).q

    def vqf_rt(ds, t, a):
        from vqf import VQF

        return VQF(float(t[1] - t[0])).updateBatch(a["gyr"], a["acc"], a["mag"])["quat9D"]

    def vqf_off(ds, t, a):
        from vqf import offlineVQF

        return offlineVQF(a["gyr"], a["acc"], a["mag"], float(t[1] - t[0]))["quat9D"]

    def fusion(ds, t, a):
        import imufusion

        # the settings of Fusion's README example (gain 0.5, ±2000 °/s, rejection 10°, timeout 5 s)
        rate = 1.0 / float(t[1] - t[0])
        s = imufusion.AhrsSettings()
        s.convention, s.gain, s.gyroscope_range = imufusion.CONVENTION_ENU, 0.5, 2000.0
        s.acceleration_rejection, s.magnetic_rejection = 10.0, 10.0
        s.rejection_timeout, s.sample_rate = 5.0 * rate, rate
        ahrs = imufusion.Ahrs()
        ahrs.set_settings(s)
        g = np.degrees(a["gyr"])
        acc = a["acc"] / 9.80665
        m = a["mag"]
        q = np.empty((len(t), 4))
        for k in range(len(t)):
            ahrs.update(g[k], acc[k], m[k])
            q[k] = ahrs.get_quaternion()
        return q

    def madgwick(ds, t, a):
        from ahrs.filters import Madgwick

        return _yaw90(Madgwick(gyr=a["gyr"], acc=a["acc"], mag=a["mag"], frequency=1.0 / float(t[1] - t[0])).Q)

    out = {
        "navinterp real time (`orient`)": (nav_rt, True),
        "navinterp offline (`orient(smooth=True)`)": (nav_off, True),
        "VQF (vqf, real time)": (vqf_rt, True),
        "offline VQF (vqf.offlineVQF)": (vqf_off, True),
        "Fusion AHRS (imufusion 1.3, README settings)": (fusion, False),
    }
    if not skip_slow:
        out["Madgwick (ahrs)"] = (madgwick, False)
    return out


def run(skip_slow: bool, repeat: int):
    files = sorted(BROAD.glob("*.hdf5"))
    if not files:
        sys.exit(f"no BROAD trials in {BROAD}")
    est = estimators(skip_slow)
    rows: dict[str, dict] = {name: {"trials": {}, "n": 0, "seconds": 0.0, "rates": {}} for name in est}
    groups = {}
    for f in files:
        ds, t, arrays, movement, group = load(f)
        groups[f.stem] = group
        for name, (fn, fast) in est.items():
            q, sec = timed(lambda fn=fn, ds=ds, t=t, arrays=arrays: fn(ds, t, arrays), repeat if fast else 1)
            rows[name]["trials"][f.stem] = total_rmse_deg(np.asarray(q, dtype=np.float64), ds.reference.quaternion,
                                                          movement)
            rows[name]["n"] += len(t)
            rows[name]["seconds"] += sec
            rows[name]["rates"][f.stem] = len(t) / sec
        print(f.stem, {k[:14]: round(v["trials"][f.stem], 2) for k, v in rows.items()}, file=sys.stderr)
    return files, groups, rows


def table(files, groups, rows) -> str:
    names = [f.stem for f in files]
    short = [n.split("_")[0] for n in names]
    lines = ["| estimator | " + " | ".join(short) + " | undisturbed mean | disturbed mean | samples/s "
             "| per trial: median / worst |",
             "|---|" + "---|" * (len(names) + 4)]
    for est, r in rows.items():
        per = [r["trials"][n] for n in names]
        und = np.mean([r["trials"][n] for n in names if groups[n] == "undisturbed"])
        dis = np.mean([r["trials"][n] for n in names if groups[n] == "disturbed"])
        rate = r["n"] / r["seconds"]
        per_rate = np.array(list(r["rates"].values()))
        lines.append(f"| {est} | " + " | ".join(f"{v:.2f}" for v in per)
                     + f" | **{und:.2f}** | **{dis:.2f}** | {rate / 1e6:.3g} M "
                     f"| {np.median(per_rate) / 1e6:.3g} / {per_rate.min() / 1e6:.3g} M |")
    legend = ", ".join(f"{s} = {n}" for s, n in zip(short, names, strict=True))
    return "\n".join(lines) + (f"\n\nTotal-angle RMSE (°) over the `movement` samples; trials: {legend}. "
                                "samples/s: all samples over the summed best times; per trial: the median and "
                                "the slowest trial's rate.")


def write_readme(text: str, command: str):
    readme = ROOT / "benchmarks" / "README.md"
    body = readme.read_text()
    block = f"{MARK_BEGIN}\n`{command}`\n\n{text}\n{MARK_END}"
    if MARK_BEGIN in body:
        head, rest = body.split(MARK_BEGIN, 1)
        body = head + block + rest.split(MARK_END, 1)[1]
    else:
        body = body.rstrip("\n") + "\n\n## Attitude on BROAD (`bench_attitude.py`)\n\n" + block + "\n"
    readme.write_text(body)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--skip-slow", action="store_true", help="leave out ahrs's Madgwick (a Python loop)")
    p.add_argument("--repeat", type=int, default=3, help="runs of the compiled estimators (best time kept)")
    p.add_argument("--write-readme", action="store_true")
    p.add_argument("--json", help="also write the per-trial figures to this file")
    args = p.parse_args()
    files, groups, rows = run(args.skip_slow, args.repeat)
    text = table(files, groups, rows)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"groups": groups, "rows": rows}, indent=1))
    if args.write_readme:
        write_readme(text, "python " + " ".join(["benchmarks/bench_attitude.py", *sys.argv[1:]]))


if __name__ == "__main__":
    main()
