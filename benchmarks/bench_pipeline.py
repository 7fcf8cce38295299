"""Speed of the interpolation methods and of the whole pipeline on a 37-hour board log.

    python benchmarks/bench_pipeline.py                 # 10 million samples (37 h at 75 Hz)
    python benchmarks/bench_pipeline.py --samples 2000000
    python benchmarks/bench_pipeline.py --kernels-only --repeat 5   # part 1 only, min–max of 5 runs

1. Linear method kernels (Rust, excluding I/O): the design rows at the fixes and the path with its
   σ at every sample, for a parallel board and for a free-moving one (an attitude per sample),
   in samples per second.
2. End to end on a simulated 37-hour thesis board log (the original hardware's storage limit):
   the `trolley-line` preset's board counts repeated back to back (each repetition starts and ends
   at rest at the origin), written in the board's hex format; then, timed: `navinterp.read`
   (parse, temperature compensation, SI conversion), the parallel-double fit to fixes at every
   100th repetition's end, and `write_solution` (path.csv with σ, residuals, calibration).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import navinterp
from navinterp import _core
from navinterp.estimate.methods import interpolate
from navinterp.export import write_solution
from navinterp.model import Fixes
from navinterp.sim import presets
from navinterp.sim.board_log_writer import write_board_log


def _range(rates: list[float]) -> str:
    lo, hi = min(rates), max(rates)
    return f"{lo:.1f}" if f"{lo:.1f}" == f"{hi:.1f}" else f"{lo:.1f}–{hi:.1f}"


def kernels(n: int, repeat: int = 1) -> None:
    print(f"kernels from {_core.__file__}")
    rng = np.random.default_rng(1)
    t = np.arange(n) / 75.0
    a = np.ascontiguousarray(rng.normal(size=(n, 3)) * 0.1)
    q = np.ascontiguousarray(np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)))
    fixes_t = np.linspace(0.0, t[-1], 50)
    x = [1.0, 1.0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    cov = np.eye(12) * 1e-4
    for label, att in (("parallel board", None), ("free-moving board", q)):
        rows, paths = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            _core.double_integration_rows(t, a, att, fixes_t)
            t1 = time.perf_counter()
            _core.double_integration_path(t, a, att, x, cov, [0.0, 0.0, -9.80665], 3)
            t2 = time.perf_counter()
            rows.append(n / (t1 - t0) / 1e6)
            paths.append(n / (t2 - t1) / 1e6)
        print(f"linear kernel, {label}, {n} samples: rows at 50 fixes {_range(rows)} M samples/s, "
              f"path + sigma {_range(paths)} M samples/s")


def pipeline(n: int) -> None:
    sc = presets.scenario("trolley-line")
    res = presets.run(sc, seed=1)
    cycle = res.counts
    reps = int(np.ceil(n / len(cycle)))
    counts = np.tile(cycle, (reps, 1))[:n]
    with tempfile.TemporaryDirectory(prefix="navinterp-bench-") as d:
        log = Path(d) / "37h.log"
        t0 = time.perf_counter()
        write_board_log(log, counts)
        print(f"wrote a {n}-line board log ({log.stat().st_size / 1e6:.0f} MB, "
              f"{n / sc.rate_hz / 3600:.1f} h at {sc.rate_hz:.2f} Hz) in {time.perf_counter() - t0:.1f} s")
        t0 = time.perf_counter()
        rec = navinterp.read(log, rate=sc.rate_hz).recording
        t1 = time.perf_counter()
        ends = np.arange(len(cycle) - 1, n, 100 * len(cycle))
        fixes = Fixes(t=rec.t[ends], position=np.zeros((len(ends), 3)), sigma=np.full((len(ends), 3), 0.05))
        sol = interpolate(rec, fixes, "parallel-double")
        t2 = time.perf_counter()
        from navinterp.export import write_path

        pq = write_path(sol, Path(d) / "path.parquet")
        t3 = time.perf_counter()
        written = write_solution(sol, Path(d) / "out")
        t4 = time.perf_counter()
        size = sum(p.stat().st_size for p in written) / 1e6
        print(f"end to end, {n} samples: read {t1 - t0:.2f} s + fit parallel-double to {len(fixes)} fixes "
              f"{t2 - t1:.2f} s + path.parquet ({pq.stat().st_size / 1e6:.0f} MB) {t3 - t2:.2f} s "
              f"= {t3 - t0:.2f} s; write_solution with path.csv ({size:.0f} MB) instead {t4 - t3:.2f} s "
              f"= {t2 - t0 + t4 - t3:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=1, help="runs of each kernel (min–max shown)")
    ap.add_argument("--kernels-only", action="store_true", help="skip the end-to-end part")
    args = ap.parse_args()
    kernels(args.samples, max(1, args.repeat))
    if not args.kernels_only:
        pipeline(args.samples)


if __name__ == "__main__":
    main()
