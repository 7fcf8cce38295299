"""Speed of the heading-integration methods and the baselines on long synthetic recordings.

Prints, per method and size (best of `--repeat` fits after a warm-up):

- `fit s`: wall time of a whole fit: the one-off O(N) work (trigonometry of the heading, the
  cumulative sums S_j, the path, velocity and σ at every sample) plus the Levenberg–Marquardt
  iterations;
- `LM s` and `evals`: the time spent inside `scipy.optimize.least_squares` (every call, including
  the second one after a branch flip) and its model evaluations. An evaluation works on the fix
  rows only (the sums S_j hold the model at every sample), so it costs O(fixes), not O(N);
- `M/s fit` = N / fit s (whole fit);
- `M/s per iter` = N × evals / fit s: samples per model evaluation, charging the whole fit to the
  evaluations (what a fit that re-evaluated the model at every sample would have to reach per
  iteration; the issue's target is >= 2 M samples/s per iteration);
- `M/s in LM` = N × evals / LM s: the same, charging only the time inside the iterations.

Run: python benchmarks/bench_heading_methods.py [--repeat R] [N ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.optimize

from navinterp.estimate.baselines import DeadReckoningLinear, RotateScale, StraightLine
from navinterp.estimate.heading_integration import HeadingIntegration, HeadingOptions
from navinterp.model import Channel, Fixes, Recording


def synthetic(n: int, rate: float = 100.0, n_fixes: int = 60, seed: int = 0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    psi = 0.3 * np.sin(2 * np.pi * t / 120.0) + 0.01 * np.cumsum(rng.standard_normal(n)) / np.sqrt(rate)
    speed = 1.2 + 0.2 * np.sin(2 * np.pi * t / 37.0)
    dt = np.diff(t, prepend=t[0])
    p = np.column_stack([np.cumsum(speed * np.cos(psi + 0.2) * dt), np.cumsum(speed * np.sin(psi + 0.2) * dt)])
    acc = np.column_stack([np.gradient(speed, t), np.zeros(n), np.full(n, 9.80665)])
    acc += 0.05 * rng.standard_normal((n, 3))
    rec = Recording(t, {"speed": Channel("speed", 1.1 * speed, "m/s"),
                        "accelerometer": Channel("accelerometer", acc, "m/s^2", ("x", "y", "z"))})
    k = np.linspace(0, n - 1, n_fixes).astype(int)
    fixes = Fixes(t[k], np.column_stack([p[k], np.full(len(k), np.nan)]), np.full((len(k), 3), 1.0))
    return rec, fixes, psi


class _LMTimer:
    """Wraps scipy.optimize.least_squares (the heading methods import it at each fit): time and
    model evaluations of every call."""

    def __init__(self):
        self.inner = scipy.optimize.least_squares
        self.seconds, self.nfev = 0.0, 0

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        res = self.inner(*args, **kwargs)
        self.seconds += time.perf_counter() - t0
        self.nfev += int(res.nfev)
        return res

    def reset(self):
        self.seconds, self.nfev = 0.0, 0


def main(sizes, repeat):
    timer = _LMTimer()
    scipy.optimize.least_squares = timer
    print(f"{'method':36s} {'N':>9s} {'fit s':>7s} {'LM s':>8s} {'evals':>5s} {'M/s fit':>8s} "
          f"{'M/s per iter':>12s} {'M/s in LM':>10s}")
    for n in sizes:
        rec, fixes, psi = synthetic(n)
        methods = [(f"heading-integration ({m})", HeadingIntegration(HeadingOptions(speed=m))) for m in
                   ("constant", "channel", "accelerometer")]
        methods += [(m.name, m) for m in (StraightLine(), DeadReckoningLinear(), RotateScale())]
        for label, m in methods:
            m.fit(rec, fixes, heading=psi)  # warm-up
            best = None
            for _ in range(repeat):
                timer.reset()
                t0 = time.perf_counter()
                m.fit(rec, fixes, heading=psi)
                run = (time.perf_counter() - t0, timer.seconds, timer.nfev)
                best = run if best is None or run[0] < best[0] else best
            dt, lm, evals = best
            if evals:
                print(f"{label:36s} {n:9d} {dt:7.3f} {lm:8.4f} {evals:5d} {n / dt / 1e6:8.2f} "
                      f"{n * evals / dt / 1e6:12.2f} {n * evals / lm / 1e6:10.0f}")
            else:  # no iterations: a closed-form baseline
                print(f"{label:36s} {n:9d} {dt:7.3f} {'-':>8s} {'-':>5s} {n / dt / 1e6:8.2f} {'-':>12s} {'-':>10s}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sizes", nargs="*", type=int, default=[1_000_000, 4_000_000])
    ap.add_argument("--repeat", type=int, default=3, help="fits per method and size; the fastest is shown")
    args = ap.parse_args()
    main(args.sizes, args.repeat)
