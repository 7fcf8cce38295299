"""Start-up: `navinterp --help` and `navinterp info` on a large board log, end to end, against the
interpreter's own start and the parse alone.

    python benchmarks/bench_startup.py                  # 3 M lines (about 147 MB, in a temp dir)
    python benchmarks/bench_startup.py --lines 1000000 --repeat 5

Every end-to-end figure is a fresh interpreter (`python -c "from navinterp.cli import run; ..."`,
what the console script runs, without a pyenv shim's own start); best and median of `--repeat`
runs, since the machines are shared and noisy. The board log is the benchmarks' random hex log
(`bench_board_log.write_log`: 12 three-digit fields, CRLF). The parse alone is
`navinterp._core.parse_board_log` (file to the count matrix) and the read `navinterp.read` (the
parse plus counts to SI, temperature compensation, saturation flags), both in this process.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "python"


def _env() -> dict:
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))


def timed_process(code: str, repeat: int) -> tuple[float, float]:
    """Best and median wall time (s) of a fresh `python -c code`."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, env=_env(), stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def timed(fn, repeat: int) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def import_time_of(module: str) -> float:
    """Cumulative import time (s) of `module` from `python -X importtime`, in a fresh interpreter."""
    r = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], env=_env(),
                       capture_output=True, text=True, check=True)
    for line in reversed(r.stderr.splitlines()):
        parts = [p.strip() for p in line.split("|")]
        if len(parts) == 3 and parts[2] == module:
            return int(parts[1]) / 1e6
    return float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lines", type=int, default=3_000_000, help="board-log lines (default 3 000 000)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per figure (default 5)")
    args = ap.parse_args()

    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(SRC))
    from bench_board_log import write_log

    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}")
    row = "{:34s} best {:6.3f} s   median {:6.3f} s"
    print(row.format("python -c pass", *timed_process("pass", args.repeat)))
    print(row.format("import numpy", *timed_process("import numpy", args.repeat)))
    print(row.format("import navinterp", *timed_process("import navinterp", args.repeat)))
    help_code = "import sys\nfrom navinterp.cli import run\nsys.exit(run(['--help']))"
    print(row.format("navinterp --help", *timed_process(help_code, args.repeat)))
    print(f"{'import navinterp.cli (-X importtime)':34s} {import_time_of('navinterp.cli'):.3f} s")

    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "big.log"
        write_log(log, args.lines)
        size = log.stat().st_size / 1e6
        info_code = f"import sys\nfrom navinterp.cli import run\nsys.exit(run(['info', {str(log)!r}, '--rate', '74']))"
        subprocess.run([sys.executable, "-c", info_code], check=True, env=_env(), stdout=subprocess.DEVNULL)  # cache
        info_best, info_med = timed_process(info_code, args.repeat)

        import navinterp
        from navinterp import _core

        parse_best, parse_med = timed(lambda: _core.parse_board_log(str(log), False, None), args.repeat)
        read_best, read_med = timed(lambda: navinterp.read(log, rate=74), args.repeat)
        print(f"board log: {args.lines} lines, {size:.0f} MB")
        print(row.format("navinterp info (end to end)", info_best, info_med))
        print(row.format("navinterp.read (in process)", read_best, read_med))
        print(row.format("parse alone (in process)", parse_best, parse_med))
        print(f"info / parse alone: {info_best / parse_best:.1f}x (best), {info_med / parse_med:.1f}x (median); "
              f"info / read: {info_best / read_best:.1f}x (best)")


if __name__ == "__main__":
    main()
