"""`navinterp batch` on many recordings: wall time with `-j 1`, `-j 2` and a 2-worker Dask
LocalCluster, side by side in one run, and what a shell loop of `navinterp run` pays per recording.

    python benchmarks/bench_batch.py                    # 100 simulated 60 s walks, reports on
    python benchmarks/bench_batch.py --n 20 --rounds 2 --loop 5

The walks are the simulator's `thesis-walk-mems` preset at 60 s (MEMS IMU, 100 Hz, 6000 samples,
three fixes; auto picks free-strapdown), seeds 1..n. Each configuration is one `navinterp batch`
process (what a user runs; `--force`, so every recording is fitted and written, report.html
included); the Dask one is given `--scheduler` of a LocalCluster (2 worker processes, 1 thread
each) started beforehand. Rounds alternate the configurations, so that the other sessions' load
falls on all of them; the best round of each is compared. The shell loop is `python -m navinterp
run ... --report` per recording for the first `--loop` walks: its wall time per recording minus
the batch's (`-j 1`) is the start-up a loop pays per recording. Per-recording figures (median,
p90, worst) are summary.csv's run_time[s]. The load average (os.getloadavg) is printed around
each timing: the machine is shared. So is the CPU time the configuration used (the batch process
and its workers, or the Dask workers: user + system s), and that over the wall time, the cores it
had on average: with Linux's autogroup scheduling (`/proc/sys/kernel/sched_autogroup_enabled`)
each login session shares one CPU slice among its processes, so on a loaded machine two processes
of one session get no more CPU than one, and the speed-up shows only when the machine is not
contended.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "python"
DURATION_S = 60.0


def _env() -> dict:
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))


def simulate(root: Path, n: int) -> Path:
    """n walks in root/walkK/ and a manifest listing them."""
    sys.path.insert(0, str(SRC))
    from navinterp.sim import presets

    lines = ["recording,fixes"]
    for k in range(1, n + 1):
        res = presets.run(presets.scenario("thesis-walk-mems", DURATION_S), k)
        presets.write(res, root / f"walk{k:03d}")
        lines.append(f"walk{k:03d}/imu.csv,walk{k:03d}/fixes.csv")
    manifest = root / "walks.csv"
    manifest.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return manifest


def load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


class CpuMeter:
    """User + system CPU s of this process's descendants (the batch process, its fork server and
    pool workers, or the Dask cluster's processes) while it runs: polled every 0.2 s, so a process
    that ends loses at most its last 0.2 s."""

    def __init__(self):
        import psutil

        self.psutil = psutil
        self.base = self._sample()
        self.seen = dict(self.base)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._poll, daemon=True)
        self.thread.start()

    def _sample(self) -> dict[int, float]:
        out = {}
        for c in self.psutil.Process().children(recursive=True):
            try:
                t = c.cpu_times()
                out[c.pid] = t.user + t.system
            except self.psutil.Error:
                pass
        return out

    def _poll(self) -> None:
        while not self.stop.wait(0.2):
            for pid, v in self._sample().items():
                self.seen[pid] = max(v, self.seen.get(pid, 0.0))

    def total(self) -> float:
        self.stop.set()
        self.thread.join()
        for pid, v in self._sample().items():
            self.seen[pid] = max(v, self.seen.get(pid, 0.0))
        return sum(v - self.base.get(pid, 0.0) for pid, v in self.seen.items())


def batch(manifest: Path, out: Path, extra: list[str]) -> tuple[float, list[float], int, float]:
    """Wall time (s) of one `navinterp batch --force` process, the per-recording run times, failures,
    CPU s used."""
    meter = CpuMeter()
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "navinterp", "batch", str(manifest), "-o", str(out), "--force",
                        *extra], env=_env(), capture_output=True, text=True)
    wall = time.perf_counter() - t
    cpu = meter.total()
    if r.returncode not in (0, 1):
        raise SystemExit(f"navinterp batch {' '.join(extra)} failed:\n{r.stderr}")
    with open(out / "summary.csv", encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    failed = sum(row["status"] == "failed" for row in rows)
    return wall, [float(row["run_time[s]"]) for row in rows if row["run_time[s]"]], failed, cpu


def shell_loop(root: Path, out: Path, n: int) -> float:
    """Wall time (s) of `navinterp run --report` on the first n walks, one process each."""
    t = time.perf_counter()
    for k in range(1, n + 1):
        d = root / f"walk{k:03d}"
        subprocess.run([sys.executable, "-m", "navinterp", "run", str(d / "imu.csv"), "--fixes", str(d / "fixes.csv"),
                        "-o", str(out / f"walk{k:03d}"), "--report"], env=_env(), check=True,
                       stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def pct(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=100, help="walks (default 100)")
    ap.add_argument("--rounds", type=int, default=1, help="rounds of the three configurations (default 1)")
    ap.add_argument("--loop", type=int, default=5, help="walks for the shell loop of navinterp run (default 5)")
    ap.add_argument("--keep", type=Path, default=None, help="work in this folder (kept) instead of a temp one")
    args = ap.parse_args()
    os.environ["PYTHONPATH"] = _env()["PYTHONPATH"]  # the cluster's worker processes import this navinterp
    from distributed import LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        print(f"cores {len(os.sched_getaffinity(0))}, load average {load()} (1/5/15 min) at the start")
        t = time.perf_counter()
        manifest = simulate(root, args.n)
        print(f"simulated {args.n} walks of {DURATION_S:g} s in {time.perf_counter() - t:.1f} s")
        results: dict[str, list[tuple[float, list[float], int, float, str]]] = {"-j 1": [], "-j 2": [], "dask 2": []}
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            for r in range(args.rounds):
                for name, extra in (("-j 1", ["-j", "1"]), ("-j 2", ["-j", "2"]),
                                    ("dask 2", ["--scheduler", cluster.scheduler_address])):
                    before = load()
                    wall, times, failed, cpu = batch(manifest, root / f"out {name}", extra)
                    results[name].append((wall, times, failed, cpu, f"{before} -> {load()}"))
                    print(f"round {r + 1} {name:7s} wall {wall:7.1f} s, CPU {cpu:7.1f} s ({cpu / wall:.2f} cores), "
                          f"{failed} failed, load {before} -> {load()}")
        before = load()
        loop_wall = shell_loop(root, root / "loop", args.loop)
        loop_load = f"{before} -> {load()}"

    print(f"\n{args.n} walks of {DURATION_S:g} s, reports on; best of {args.rounds} round(s)")
    print("| configuration | wall s | per recording s (wall / n) | speed-up vs -j 1 | CPU s (cores on average) | "
          "run time per recording median / p90 / worst s | load avg during |")
    print("|---|---:|---:|---:|---:|---|---|")
    best = {name: min(v, key=lambda x: x[0]) for name, v in results.items()}
    base = best["-j 1"][0]
    for name, (wall, times, failed, cpu, ld) in best.items():
        fail = f" ({failed} failed)" if failed else ""
        print(f"| batch {name}{fail} | {wall:.1f} | {wall / args.n:.3f} | {base / wall:.2f}x | "
              f"{cpu:.1f} ({cpu / wall:.2f}) | {statistics.median(times):.3f} / {pct(times, 0.9):.3f} / "
              f"{max(times):.3f} | {ld} |")
    per_loop = loop_wall / args.loop
    print(f"| shell loop of navinterp run --report ({args.loop} walks) | {loop_wall:.1f} | {per_loop:.3f} | "
          f"{(base / args.n) / per_loop:.2f}x | | | {loop_load} |")
    print(f"\nstart-up a shell loop pays per recording: {per_loop - base / args.n:.3f} s "
          f"(loop {per_loop:.3f} s vs batch -j 1 {base / args.n:.3f} s per recording)")
    print(f"-j 2 vs -j 1: {base / best['-j 2'][0]:.2f}x (target >= 1.7x); "
          f"dask 2 workers vs -j 1: {base / best['dask 2'][0]:.2f}x")


if __name__ == "__main__":
    main()
