"""Many recordings at once: `navinterp batch MANIFEST -o DIR` and `navinterp.batch(rows, DIR)`.

Each recording's outputs are exactly `navinterp run`'s, in `DIR/<name>/`; a recording whose
complete output set (of the same input files) is already there is skipped unless forced; one that
fails is reported with the one-line error `run` would print, and the others go on. `DIR/summary.csv`
and `DIR/index.html` summarise the batch. Modules: `manifest` (the rows and their names), `job`
(one recording), `runner` (local processes or Dask), `summary` (summary.csv, index.html).

    import navinterp
    table = navinterp.batch("walks.csv", "out", n_jobs=2)        # a pandas DataFrame
    table = navinterp.batch(rows, "out", client=dask_client)     # on a Dask cluster

`navinterp.batch` is this module, and calling it calls `batch` below.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .manifest import Row, as_rows, glob_rows, read_manifest
from .runner import run_batch

__all__ = ["Row", "as_rows", "batch", "glob_rows", "read_manifest", "run_batch"]


def batch(rows: str | Path | Iterable[Row | Mapping[str, Any]], output: str | Path, *, n_jobs: int | None = None,
          client=None, force: bool = False, report: bool = True, progress: bool = True):
    """Run `navinterp run` on every recording of `rows` into `output/<name>/` and write
    `output/summary.csv` and `output/index.html`; returns the summary as a pandas DataFrame
    (columns as in summary.csv: name, recording, status, method, fixes, residual_rms[m],
    loo_error[m], duration[s], run_time[s], error).

    `rows`: a manifest file (CSV or TOML), or Row objects or mappings with the manifest's keys
    (recording, fixes, method, options, name; paths relative to the current folder). `n_jobs`:
    local worker processes (default one per core); `client`: a Dask distributed Client instead.
    `force`: redo recordings whose complete output set is already there. A recording that fails
    has status "failed" and its error line; nothing is raised for it.

    pandas is needed for the DataFrame (`pip install navinterp[pandas]`), checked before any work;
    `run_batch` gives the same rows as a list of dicts without it."""
    try:
        import pandas  # noqa: F401
    except ImportError:
        raise ImportError("navinterp.batch returns a pandas DataFrame and needs pandas (pip install "
                          "'navinterp[pandas]'); navinterp.batch.run_batch gives the same summary as a list of "
                          "dicts, and `navinterp batch` writes it as summary.csv, without pandas") from None
    from .summary import to_dataframe

    checked = read_manifest(rows) if isinstance(rows, (str, Path)) else as_rows(rows)
    return to_dataframe(run_batch(checked, output, n_jobs=n_jobs, client=client, report=report, force=force,
                            progress=progress))


class _CallableModule(types.ModuleType):
    """`navinterp.batch(...)` works whether `navinterp.batch` was reached as the attribute or imported
    as this package (the import system sets the package as the attribute)."""

    def __call__(self, *args, **kwargs):
        return batch(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
