"""Speed of the free-strapdown fit (a nonlinear method: Levenberg–Marquardt over the linear
double-integration model with the attitude errors' columns).

    python benchmarks/bench_strapdown_fit.py                 # 600 s and 1800 s circles, MEMS, 100 Hz
    python benchmarks/bench_strapdown_fit.py --durations 600 --repeat 3

A simulated walk in circles (MEMS IMU, 100 Hz, no rests but the ends, a fix every 30 s), read back
through the generic CSV reader, fitted with `interpolate(..., "free-strapdown")`. Printed per
duration: samples, unknowns moving the attitude, iterations (accepted Levenberg–Marquardt steps;
each also re-integrates the gyro and evaluates the cost once or more), whole-fit time, the rates
samples / fit time and samples × iterations / fit time ("per iteration", whole fit) and / the time of the iterations
alone (`metadata["iterations_s"]`: without the attitude filter before and the path after), and the
attitude-error column kernel alone (one call over the recording with every unknown).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import navinterp
from navinterp import _core
from navinterp.estimate.attitude_errors import AttitudeErrors, offset_knots
from navinterp.estimate.methods import interpolate
from navinterp.sim import presets
from navinterp.sim.fixes import reference_fixes


def case(duration: float):
    sc = presets.scenario("circle", board="mems", duration=duration)
    res = presets.run(sc, seed=0)
    with tempfile.TemporaryDirectory() as d:
        presets.write(res, d)
        rec = navinterp.read(Path(d) / "imu.csv").recording
    fixes, _ = reference_fixes(sc.trajectory, np.append(np.arange(0.0, rec.t[-1], 30.0), rec.t[-1]))
    return sc, res, rec, fixes


def kernel_time(rec, fixes, repeat: int) -> tuple[float, int]:
    t = rec.t
    q = rec["gyroscope"].data[:, :1] * 0 + np.array([1.0, 0, 0, 0])  # the kernel's cost does not depend on q
    C = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    errors = AttitudeErrors(t, C, rec["accelerometer"].data, rec["gyroscope"].data,
                            offset_knots=offset_knots(t, fixes.t, 20.0, 40))
    times = np.ascontiguousarray(fixes.t)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        _core.attitude_error_columns(t, np.ascontiguousarray(C), np.ascontiguousarray(errors.specific_force),
                                     np.ascontiguousarray(errors.rate), errors._bases(), times, [])
        best = min(best, time.perf_counter() - t0)
    return best, errors.n_attitude


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--durations", type=float, nargs="*", default=[600.0, 1800.0])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    print("| samples | attitude unknowns | iterations (attitudes integrated) | fit (s) | iterating (s) | samples/s "
          "| samples x iterations/s, whole fit | samples x iterations/s, iterating | column kernel (s) "
          "| kernel samples/s | max error (m) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for duration in args.durations:
        sc, res, rec, fixes = case(duration)
        decl = sc.magnetometer.earth.declination_deg
        best, sol = np.inf, None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            sol = interpolate(rec, fixes, "free-strapdown", declination_deg=decl)
            best = min(best, time.perf_counter() - t0)
        n = len(rec)
        iters = len(sol.metadata["iteration_steps_rad"])
        k, p = kernel_time(rec, fixes, max(args.repeat, 3))
        err = np.linalg.norm((sol.position - res.truth.p)[:, :2], axis=1).max()
        loop = sol.metadata["iterations_s"]
        print(f"| {n} | {p} | {iters} ({sol.metadata['attitudes_integrated']}) | {best:.2f} | {loop:.2f} "
              f"| {n / best / 1e6:.2f} M | {n * iters / best / 1e6:.2f} M | {n * iters / loop / 1e6:.2f} M "
              f"| {k:.3f} | {n / k / 1e6:.1f} M | {err:.2f} |")


if __name__ == "__main__":
    main()
