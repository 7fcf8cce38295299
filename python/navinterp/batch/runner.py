"""Running a batch: the recordings' tasks spread over local worker processes (one per core by
default) or a Dask distributed cluster, with a progress bar, then summary.csv and index.html.

Local workers come from a process pool whose processes import navinterp once (forked from a
server that has imported it, where the platform has one): a recording costs its own work, not an
interpreter's start-up. With `-j 1` the recordings run in this process, one after the other.

On Dask each recording is one task (`client.submit`); the workers must see the recordings and DIR
at the same paths (a shared file system) and have navinterp installed.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from ..errors import NavinterpError
from .job import STATUS_FAILED, Task, run_task, warm_up
from .manifest import Row, assign_names


def default_jobs() -> int:
    """One process per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def make_tasks(rows: Sequence[Row], output: Path, report: bool = True, force: bool = False) -> list[Task]:
    """One task per row, its folder `output/<name>` by the naming rule (`manifest.assign_names`)."""
    from ..export.manifest import check_folder

    check_folder(output)
    names = assign_names(rows)
    return [Task(name, str(r.recording), dict(r.params), str(output / name), report, force)
            for r, name in zip(rows, names, strict=True)]


def _local(tasks: Sequence[Task], n_jobs: int, work: Callable[[Task], dict[str, Any]] = run_task
           ) -> Iterator[tuple[int, dict[str, Any]]]:
    """(index, summary row) of each task as it completes; `work` runs one (a module-level function)."""
    if n_jobs == 1:
        for k, t in enumerate(tasks):
            yield k, work(t)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    methods = multiprocessing.get_all_start_methods()
    ctx: multiprocessing.context.BaseContext
    if "forkserver" in methods:  # the server imports navinterp once; each worker is a fork of it
        server = multiprocessing.get_context("forkserver")
        server.set_forkserver_preload(["navinterp.batch._warm"])  # warmed once, in the server
        ctx, init = server, None
    else:  # each worker warms itself up
        ctx, init = multiprocessing.get_context("spawn"), warm_up
    with ProcessPoolExecutor(max_workers=n_jobs, mp_context=ctx, initializer=init) as pool:
        futures = {pool.submit(work, t): k for k, t in enumerate(tasks)}
        for fut in as_completed(futures):
            k = futures[fut]
            try:
                yield k, fut.result()
            except BrokenProcessPool:
                yield k, _lost(tasks[k], "a worker process ended abruptly (killed, out of memory or crashed) "
                               "while this recording was queued or running; run the batch again")


def _dask(tasks: Sequence[Task], client) -> Iterator[tuple[int, dict[str, Any]]]:
    import uuid

    from distributed import as_completed

    try:  # each worker imports navinterp once, before the first recording (as the local pool's do)
        client.run(warm_up)
    except Exception as e:
        raise NavinterpError(f"the Dask workers cannot prepare navinterp ({type(e).__name__}: "
                             f"{' '.join(str(e).split())}); install navinterp (and the same version) on "
                             "every worker") from None
    run = uuid.uuid4().hex[:12]  # keys unique to this batch on a shared cluster
    futures = {client.submit(run_task, _absolute(t), key=f"navinterp-batch-{run}-{t.name}", pure=False): k
               for k, t in enumerate(tasks)}
    for fut in as_completed(list(futures)):
        k = futures[fut]
        try:
            yield k, fut.result()
        except Exception as e:  # a worker lost (KilledWorker), or the task could not be sent
            yield k, _lost(tasks[k], f"the Dask task failed ({type(e).__name__}: {' '.join(str(e).split())})")


def _absolute(task: Task) -> Task:
    """The task with absolute paths: a Dask worker's current folder is not this process's. (Local
    workers keep the paths as given, so that reports and error lines read as `run`'s would.)"""
    from dataclasses import replace

    params = {k: (v.absolute() if isinstance(v, Path) else v) for k, v in task.params.items()}
    return replace(task, params=params, output=str(Path(task.output).absolute()))


def _lost(task: Task, why: str) -> dict[str, Any]:
    nan = float("nan")
    return {"name": task.name, "recording": task.recording, "status": STATUS_FAILED, "method": "", "fixes": None,
            "residual_rms_m": nan, "loo_error_m": nan, "duration_s": nan, "run_time_s": nan,
            "error": f"navinterp: error: {task.recording}: {why}", "report": ""}


def connect(address: str):
    """A Dask distributed Client of the scheduler at `address` (Dask is the optional extra `dask`)."""
    try:
        from distributed import Client
    except ImportError:
        raise NavinterpError("--scheduler needs Dask distributed, which is not installed: pip install "
                             "'navinterp[dask]' (or dask[distributed])") from None
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError) as e:
        raise NavinterpError(f"--scheduler {address}: cannot connect ({' '.join(str(e).split())})") from None


def run_batch(rows: Sequence[Row], output: str | Path, *, n_jobs: int | None = None, client=None,
              report: bool = True, force: bool = False, progress: bool = True,
              on_result: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Run every row (checked Rows: `manifest.read_manifest`, `glob_rows`, `as_rows`) into
    `output/<name>/`, then write `output/summary.csv` and `output/index.html`; returns the summary
    rows in the rows' order. `client`: a Dask distributed Client (else local, `n_jobs` processes,
    default one per core)."""
    from tqdm import tqdm

    from .summary import write_index, write_summary

    output = Path(output)
    tasks = make_tasks(rows, output, report, force)
    output.mkdir(parents=True, exist_ok=True)
    if client is not None and n_jobs is not None:
        raise NavinterpError("give n_jobs (local processes) or a Dask client, not both")
    jobs = max(1, min(n_jobs or default_jobs(), len(tasks)))
    if n_jobs is not None and n_jobs < 1:
        raise NavinterpError(f"n_jobs = {n_jobs}: at least 1 process")
    results: list[dict[str, Any] | None] = [None] * len(tasks)
    stream: Iterable[tuple[int, dict[str, Any]]] = _dask(tasks, client) if client is not None else _local(tasks, jobs)
    done = failed = 0
    with tqdm(total=len(tasks), desc="batch", unit="rec", file=sys.stderr, disable=not progress or None,
              dynamic_ncols=True) as bar:
        bar.set_postfix_str(f"done 0, failed 0, remaining {len(tasks)}")
        for k, res in stream:
            results[k] = res
            if res["status"] == STATUS_FAILED:
                failed += 1
            else:
                done += 1
            bar.update(1)
            bar.set_postfix_str(f"done {done}, failed {failed}, remaining {len(tasks) - done - failed}")
            if on_result is not None:
                on_result(res)
    final = [r for r in results if r is not None]
    write_summary(final, output / "summary.csv")
    write_index(final, output / "index.html")
    return final
