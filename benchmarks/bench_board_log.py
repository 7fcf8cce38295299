"""Board-log parser: throughput against a plain Python parse, and peak memory on a 37-hour log.

    python benchmarks/bench_board_log.py              # throughput (about 100 MB) + memory (10 M lines)
    python benchmarks/bench_board_log.py --lines 2000000 --skip-memory

Throughput: the Rust parser (navinterp._core.parse_board_log, file to NumPy arrays) and the plain
Python parse (`line.split(",")` + `int(x, 16)` into a list) read the same file in the same run; the
ratio is what counts, since the machines are shared and noisy. Memory: a fresh process parses a
10-million-line log (the original hardware's 37-hour storage limit at 74 Hz); its peak resident set
above the interpreter's baseline is compared with the bytes of the arrays it returns.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

LINE_BYTES = 12 * 3 + 11 + 2  # 12 three-digit hex fields, 11 commas, CRLF


def write_log(path: Path, n_lines: int, seed: int = 1) -> None:
    """A board log of `n_lines` CRLF lines with three-digit hex values (0x100..0xFFF), written in
    blocks so that even 10 M lines need little memory."""
    rng = np.random.default_rng(seed)
    hexdigits = np.frombuffer(b"0123456789ABCDEF", dtype=np.uint8)
    block = 500_000
    with open(path, "wb") as f:
        for start in range(0, n_lines, block):
            n = min(block, n_lines - start)
            v = rng.integers(0x100, 0x1000, size=(n, 12))
            out = np.empty((n, LINE_BYTES), dtype=np.uint8)
            for j in range(12):
                c = 4 * j
                out[:, c] = hexdigits[(v[:, j] >> 8) & 0xF]
                out[:, c + 1] = hexdigits[(v[:, j] >> 4) & 0xF]
                out[:, c + 2] = hexdigits[v[:, j] & 0xF]
                if j < 11:
                    out[:, c + 3] = ord(",")
            out[:, -2] = ord("\r")
            out[:, -1] = ord("\n")
            f.write(out.tobytes())


def python_parse(path: Path) -> list[list[int]]:
    rows = []
    with open(path) as f:
        for line in f:
            rows.append([int(x, 16) for x in line.split(",")])
    return rows


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


# Peak RSS from /proc (VmHWM), which starts afresh at exec; ru_maxrss can carry the parent's peak.
MEMORY_CHILD = r"""
import json, sys, time
import numpy as np
from navinterp import _core
def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
base = hwm()
t0 = time.perf_counter()
out = _core.parse_board_log(sys.argv[1])
dt = time.perf_counter() - t0
peak = hwm()
arrays = out["counts"].nbytes + out["line_numbers"].nbytes
print(json.dumps({"base": base, "peak": peak, "arrays": arrays, "seconds": dt, "n": int(out["counts"].shape[0])}))
"""

E2E_CHILD = r"""
import sys, time
import navinterp
t0 = time.perf_counter()
ds = navinterp.read(sys.argv[1], rate=74.45)
print(time.perf_counter() - t0, len(ds.recording))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lines", type=int, default=2_000_000, help="lines of the throughput log (default 2e6)")
    ap.add_argument("--python-lines", type=int, default=200_000, help="lines the plain Python parse reads")
    ap.add_argument("--memory-lines", type=int, default=10_000_000, help="lines of the memory log (37 h)")
    ap.add_argument("--skip-memory", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from navinterp import _core

    with tempfile.TemporaryDirectory(prefix="navinterp-bench-") as tmp:
        big = Path(tmp) / "big.log"
        small = Path(tmp) / "small.log"
        write_log(big, args.lines)
        write_log(small, args.python_lines)
        mb_big = big.stat().st_size / 1e6
        mb_small = small.stat().st_size / 1e6
        _core.parse_board_log(str(big))  # warm the page cache
        t_rust = best_of(lambda: _core.parse_board_log(str(big)), args.repeat)
        t_rust_small = best_of(lambda: _core.parse_board_log(str(small)), args.repeat)
        t_py = best_of(lambda: python_parse(small), max(1, args.repeat - 1))
        rust_mbs = mb_big / t_rust
        print(f"board-log parse, {args.lines} lines ({mb_big:.1f} MB): Rust {t_rust:.3f} s = {rust_mbs:.0f} MB/s")
        print(f"same run, {args.python_lines} lines ({mb_small:.1f} MB): Rust {t_rust_small:.4f} s = "
              f"{mb_small / t_rust_small:.0f} MB/s; plain Python split+int(x,16) {t_py:.3f} s = "
              f"{mb_small / t_py:.1f} MB/s")
        print(f"ratio Rust / plain Python on the same file: {t_py / t_rust_small:.1f}x")

        if not args.skip_memory:
            huge = Path(tmp) / "huge.log"
            write_log(huge, args.memory_lines, seed=2)
            env = dict(os.environ)
            res = subprocess.run([sys.executable, "-c", MEMORY_CHILD, str(huge)], capture_output=True, text=True,
                                 env=env, check=True)
            r = json.loads(res.stdout)
            grown = r["peak"] - r["base"]
            print(f"memory, {r['n']} lines ({huge.stat().st_size / 1e6:.0f} MB file): output arrays "
                  f"{r['arrays'] / 2**20:.0f} MiB, peak RSS above baseline {grown / 2**20:.0f} MiB = "
                  f"{grown / r['arrays']:.2f}x the output (limit 2x); parse {r['seconds']:.2f} s = "
                  f"{huge.stat().st_size / 1e6 / r['seconds']:.0f} MB/s")
            res = subprocess.run([sys.executable, "-c", E2E_CHILD, str(huge)], capture_output=True, text=True,
                                 env=env, check=True)
            seconds, n = res.stdout.split()
            print(f"end to end, navinterp.read(rate=74.45) of the same log to SI channels (temperature "
                  f"compensated): {float(seconds):.2f} s for {n} samples")


if __name__ == "__main__":
    main()
