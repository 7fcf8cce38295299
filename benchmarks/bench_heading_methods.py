"""Speed of the heading-integration methods and the baselines on long synthetic recordings.

Prints, per method and size: wall time of a whole fit (the O(N) cumulative sums, the LM
iterations on the fix rows, the path and its σ at every sample), the number of model evaluations,
and samples/s = N / (fit time / evaluations), i.e. samples processed per iteration-equivalent,
beside N / fit time (the whole fit). Run: python benchmarks/bench_heading_methods.py [N ...]
"""

from __future__ import annotations

import sys
import time

import numpy as np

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


def main(sizes):
    print(f"{'method':34s} {'N':>10s} {'fit s':>8s} {'evals':>6s} {'Msamples/s/iter':>16s} {'Msamples/s fit':>15s}")
    for n in sizes:
        rec, fixes, psi = synthetic(n)
        methods = [(f"heading-integration ({m})", HeadingIntegration(HeadingOptions(speed=m))) for m in
                   ("constant", "channel", "accelerometer")]
        methods += [(m.name, m) for m in (StraightLine(), DeadReckoningLinear(), RotateScale())]
        for label, m in methods:
            m.fit(rec, fixes, heading=psi)  # warm-up
            t0 = time.perf_counter()
            sol = m.fit(rec, fixes, heading=psi)
            dt = time.perf_counter() - t0
            evals = int(sol.metadata.get("nfev", 1))
            print(f"{label:34s} {n:10d} {dt:8.3f} {evals:6d} {n * evals / dt / 1e6:16.1f} {n / dt / 1e6:15.2f}")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [1_000_000, 4_000_000])
