"""Speed and memory of the navigation filter and smoother (the `smoother` method's core pass).

    python benchmarks/bench_smoother_speed.py            # 1e5 and 1e6 samples, fixes at 1 and 5 Hz
    python benchmarks/bench_smoother_speed.py --memory   # also 10 h at 200 Hz (7.2 M samples), peak RSS
    python benchmarks/bench_smoother_speed.py --states   # also with the optional states (21, 27)
    python benchmarks/bench_smoother_speed.py --baseline OTHER/_core.abi3.so   # 15 states, this build
                                                          # against another, interleaved in one run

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


def one_pass(n: int, fix_rate: float, epoch: float | None = None, rate: float = RATE, *, core=None,
             scale_factors: bool = False, temperature: bool = False, cpu: bool = False) -> tuple[float, int]:
    """Best of 3 wall times (s) of one forward + backward pass, and its epochs. `epoch`: the
    longest time between covariance epochs (None: the method's default, 0.1 s, at most 1e5).
    `core`: the extension module to time (default navinterp._core); `scale_factors`,
    `temperature`: the optional states (a 2 K ramp for the coefficients). `cpu`: this thread's CPU
    time instead of the wall time (the pass runs on the calling thread; other sessions' load then
    matters less)."""
    if core is None:
        from navinterp import _core as core

    t, gyro, accel = recording(n, rate=rate)
    ft, fp, fs = fixes(t, fix_rate)
    z = np.zeros((0, 3))
    sigma = [1.0] * 3 + [0.5] * 3 + [0.05] * 3 + [0.1] * 3 + [0.01] * 3
    extra: dict = {}
    if scale_factors:
        sigma += [0.01] * 6
        extra["scale_factors"] = True
    if temperature:
        sigma += [1e-3] * 3 + [1e-4] * 3
        extra.update(temperature_coefficients=True, temperature=np.linspace(0.0, 2.0, n))
    args = (t, gyro, accel, ft, fp, fs, np.zeros(0), z, z, [1.0, 0.0, 0.0, 0.0], [100 * 2 * np.pi / 600, 0, 0],
            [0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, sigma)
    best = np.inf
    clock = time.thread_time if cpu else time.perf_counter
    for _ in range(3):
        t0 = clock()
        out = core.navigation_filter(*args, noise=[5e-3, 5e-4, 3e-4, 3e-5],
                                     epoch_interval=epoch if epoch is not None else max(0.1, t[-1] / 1e5), **extra)
        best = min(best, clock() - t0)
        epochs = len(out["epoch_t"])
        del out  # one pass's output at a time (the next pass would run beside it: the peak of two)
    return best, epochs


def load_core(path: str):
    """Another build of the extension (a `_core.abi3.so`), imported beside this one."""
    import importlib.util
    import types

    sys.modules.setdefault("_baseline", types.ModuleType("_baseline"))
    spec = importlib.util.spec_from_file_location("_baseline._core", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def compare(path: str, rounds: int = 3, rows: int = 5) -> None:
    """The 15-state pass of this build and of the one at `path`, interleaved (`rounds` times
    each, the order swapped every round, best of 3 passes per round): samples/s and their ratios
    measured side by side, of the wall time and of the thread's CPU time (user + system: on a
    quiet machine the wall time; on a loaded one the wall time also counts the waits for a core)."""
    from navinterp import _core

    other = load_core(path)
    for core in (_core, other):  # warm-up: the first passes of a process pay its page faults
        one_pass(100_000, 1.0, core=core)
    print(f"15 error states, this build ({_core.__file__}) against {path}; best of {rounds} rounds × 3 passes, "
          "interleaved:\n")
    print("| IMU | samples | fixes | epochs | this build, wall | other build, wall | this build, CPU "
          "| other build, CPU | speed ratio, wall | speed ratio, CPU |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for imu_rate, n, rate, epoch in ((200.0, 1_000_000, 1.0, None), (200.0, 1_000_000, 5.0, None),
                                     (200.0, 1_000_000, 1.0, 1.0), (100.0, 1_000_000, 1.0, None),
                                     (100.0, 1_000_000, 5.0, None))[:rows]:
        best = {(c, cpu): np.inf for c in ("mine", "other") for cpu in (False, True)}
        for r in range(rounds):
            order = [("mine", _core), ("other", other)]
            for name, core in order if r % 2 == 0 else order[::-1]:
                for cpu in (False, True):
                    best[name, cpu] = min(best[name, cpu], one_pass(n, rate, epoch, imu_rate, core=core, cpu=cpu)[0])
        what = "every 0.1 s" if epoch is None else "at the fixes"
        print(f"| {imu_rate:g} Hz | {n:.0e} | {rate:g} Hz | {what} | {n / best['mine', False] / 1e6:.2f} M | "
              f"{n / best['other', False] / 1e6:.2f} M | {n / best['mine', True] / 1e6:.2f} M | "
              f"{n / best['other', True] / 1e6:.2f} M | {best['other', False] / best['mine', False]:.3f} | "
              f"{best['other', True] / best['mine', True]:.3f} |")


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
    ap.add_argument("--states", action="store_true", help="also time the optional states (21 and 27)")
    ap.add_argument("--baseline", default=None, help="another build's _core.abi3.so: 15 states side by side")
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        peak_memory(a.child)
        return
    if a.baseline:
        compare(a.baseline)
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
    if a.states:
        print("\nWith the optional states (200 Hz, 10⁶ samples, epochs every 0.1 s):\n")
        print("| states | fixes 1 Hz | fixes 5 Hz |")
        print("|---|---|---|")
        for label, sf, tc in (("15", False, False), ("21: scale factors", True, False),
                              ("21: temperature coefficients", False, True), ("27: both", True, True)):
            r = [1e6 / one_pass(1_000_000, rate, scale_factors=sf, temperature=tc)[0] / 1e6 for rate in (1.0, 5.0)]
            print(f"| {label} | {r[0]:.2f} M | {r[1]:.2f} M |")
    if a.memory:
        n = int(10 * 3600 * RATE)
        out = subprocess.run([sys.executable, __file__, "--child", str(n)], capture_output=True, text=True, check=True)
        sec, epochs, mb = out.stdout.split()
        print(f"\n10 h at 200 Hz ({n} samples), fixes at 1 Hz: one pass {float(sec):.1f} s "
              f"({n / float(sec) / 1e6:.2f} M samples/s), {epochs} epochs, peak resident memory {mb} MB "
              "(inputs and outputs included)")


if __name__ == "__main__":
    main()
