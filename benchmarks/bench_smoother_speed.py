"""Speed and memory of the navigation filter and smoother (the `smoother` method's core pass).

    python benchmarks/bench_smoother_speed.py            # 1e5 and 1e6 samples, fixes at 1 and 5 Hz
    python benchmarks/bench_smoother_speed.py --memory   # also 10 h at 200 Hz (7.2 M samples), peak RSS

A synthetic recording (a board moving on a slow circle at 200 Hz with white sensor noise and
constant biases; the error-state filter does the same work whatever the motion) with position
fixes at the given rate. Timed: one forward filter + backward smoother pass over all samples (15
error states), and the whole `smoother` method (heading hypotheses, clock-offset search and the
final pass) on the shorter recordings. Samples/s = IMU samples / wall time; best of 3 runs.
Peak memory is the resident set of a fresh process that builds the recording and runs one pass.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import time

import numpy as np

RATE = 200.0


def recording(n: int, seed: int = 0, rate: float = RATE):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    w = 2 * np.pi / 600.0  # one turn in 10 minutes, radius 100 m
    gyro = np.zeros((n, 3))
    gyro[:, 2] = w
    accel = np.zeros((n, 3))
    accel[:, 1] = w * w * 100.0  # centripetal, body y toward the centre (body x along the track)
    accel[:, 2] = 9.80665
    gyro += 1e-3 + 2e-3 * rng.standard_normal((n, 3))
    accel += 0.02 + 0.02 * rng.standard_normal((n, 3))
    return t, gyro, accel


def fixes(t: np.ndarray, rate: float):
    ft = np.arange(t[0], t[-1], 1.0 / rate)
    w = 2 * np.pi / 600.0
    p = np.column_stack([100 * np.sin(w * ft), 100 * (1 - np.cos(w * ft)), np.zeros_like(ft)])
    return ft, p, np.full_like(p, 0.5)


def one_pass(n: int, fix_rate: float, epoch: float | None = None, rate: float = RATE) -> tuple[float, int]:
    """Best of 3 wall times (s) of one forward + backward pass, and its epochs. `epoch`: the
    longest time between covariance epochs (None: the method's default, 0.1 s, at most 1e5)."""
    from navinterp import _core

    t, gyro, accel = recording(n, rate=rate)
    ft, fp, fs = fixes(t, fix_rate)
    z = np.zeros((0, 3))
    args = (t, gyro, accel, ft, fp, fs, np.zeros(0), z, z, [1.0, 0.0, 0.0, 0.0], [100 * 2 * np.pi / 600, 0, 0],
            [0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [1.0] * 3 + [0.5] * 3 + [0.05] * 3 + [0.1] * 3 + [0.01] * 3)
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        out = _core.navigation_filter(*args, noise=[5e-3, 5e-4, 3e-4, 3e-5],
                                      epoch_interval=epoch if epoch is not None else max(0.1, t[-1] / 1e5))
        best = min(best, time.perf_counter() - t0)
    return best, len(out["epoch_t"])


def whole_method(n: int, fix_rate: float) -> float:
    from navinterp.estimate.methods import interpolate
    from navinterp.model import Channel, Fixes, Recording

    t, gyro, accel = recording(n)
    ft, fp, fs = fixes(t, fix_rate)
    rec = Recording(t, {"gyroscope": Channel("gyroscope", gyro, "rad/s", ("x", "y", "z")),
                        "accelerometer": Channel("accelerometer", accel, "m/s^2", ("x", "y", "z"))})
    fx = Fixes(ft, fp, sigma=fs)
    t0 = time.perf_counter()
    interpolate(rec, fx, "smoother", time_offset_s=0.0)
    return time.perf_counter() - t0


def peak_memory(n: int) -> None:
    """Child process: one pass over n samples with fixes at 1 Hz, then print the peak RSS (MB)."""
    one_pass_seconds, epochs = one_pass(n, 1.0)
    print(f"{one_pass_seconds:.2f} {epochs} {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--memory", action="store_true")
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        peak_memory(a.child)
        return
    print("One forward + backward pass (15 error states), IMU samples per second; epochs every 0.1 s (the "
          "default: constraints applied at 10 Hz) or at the fixes only:\n")
    print("| IMU | samples | fixes | epochs every 0.1 s | epochs at the fixes | whole `smoother` method |")
    print("|---|---|---|---|---|---|")
    for imu_rate in (200.0, 100.0):
        for n in (100_000, 1_000_000):
            for rate in (1.0, 5.0):
                sec, epochs = one_pass(n, rate, rate=imu_rate)
                sec_f, epochs_f = one_pass(n, rate, epoch=1.0 / rate, rate=imu_rate)
                whole = whole_method(n, rate) if (n <= 100_000 and imu_rate == RATE) else float("nan")
                w = f"{n / whole / 1e6:.2f} M ({whole:.2f} s)" if np.isfinite(whole) else ""
                print(f"| {imu_rate:g} Hz | {n:.0e} | {rate:g} Hz | {n / sec / 1e6:.2f} M ({epochs} epochs) | "
                      f"{n / sec_f / 1e6:.2f} M ({epochs_f}) | {w} |")
    if a.memory:
        n = int(10 * 3600 * RATE)
        out = subprocess.run([sys.executable, __file__, "--child", str(n)], capture_output=True, text=True, check=True)
        sec, epochs, mb = out.stdout.split()
        print(f"\n10 h at 200 Hz ({n} samples), fixes at 1 Hz: one pass {float(sec):.1f} s "
              f"({n / float(sec) / 1e6:.2f} M samples/s), {epochs} epochs, peak resident memory {mb} MB "
              "(inputs and outputs included)")


if __name__ == "__main__":
    main()
