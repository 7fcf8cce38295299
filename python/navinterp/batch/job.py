"""One recording of a batch, as a worker runs it: skip it when its complete output set is already
there, else do what `navinterp run` does (`estimate.cli.solve_and_write`: the same files, the same
manifest), and give back its summary row. Never raises for the recording's own failure: its error
is the one line `run` would print (`cli.error_line`), so one bad recording does not stop a batch.

The summary row is read from the output set's files (calibration.json, residuals.csv, path.csv),
so a skipped recording's row is the one its run gave.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import NavinterpError
from ..export.manifest import MANIFEST, verify_set

REPORT = "report.html"
STATUS_OK, STATUS_SKIPPED, STATUS_FAILED = "ok", "skipped", "failed"


@dataclass(frozen=True)
class Task:
    """What a worker is sent: the folder name, the recording's parsed `run` parameters (without the
    output folder and the report flag), the output folder and whether to redo a complete set."""

    name: str
    recording: str
    params: dict[str, Any]
    output: str
    report: bool = True
    force: bool = False


def current_inputs(params: dict[str, Any]) -> list[dict[str, str]]:
    """The inputs as `run`'s manifest lists them (role, file name, SHA-256)."""
    from ..export.atomic import sha256

    given = [("recording", params["recording"])]
    if params.get("fixes_path") is not None:
        given.append(("fixes", params["fixes_path"]))
    return [{"role": role, "name": Path(p).name, "sha256": sha256(p)} for role, p in given]


def up_to_date(task: Task) -> bool:
    """A complete, consistent `run` output set of the same input files (by SHA-256), with the
    report when one is asked for, and by the method asked for (unless auto)."""
    folder = Path(task.output)
    if not (folder / MANIFEST).is_file():
        return False
    try:
        d = verify_set(folder)
        if d.get("command") != "run" or d.get("inputs") != current_inputs(task.params):
            return False
        if task.report and REPORT not in d["files"]:
            return False
        method = task.params.get("method", "auto")
        if method != "auto":
            chosen = json.loads((folder / "calibration.json").read_text(encoding="utf-8")).get("method", "")
            if str(chosen).split(" (")[0] != method:
                return False
    except (NavinterpError, OSError, ValueError):
        return False
    return True


def set_summary(folder: Path) -> dict[str, Any]:
    """The figures of one output set: method chosen, fixes, residual rms (m), cross-validation
    error (m, NaN where auto did not cross-validate), duration of the path (s)."""
    cal = json.loads((folder / "calibration.json").read_text(encoding="utf-8"))
    rms = float("nan")
    n_fixes = 0
    with open(folder / "residuals.csv", encoding="utf-8") as f:
        header_seen = False
        for line in f:
            if line.startswith("#"):
                if line.startswith("# residual_rms_m:"):
                    rms = float(line.split(":", 1)[1])
            elif not header_seen:
                header_seen = True
            elif line.strip():
                n_fixes += 1
    return {"method": cal.get("method", ""), "fixes": n_fixes, "residual_rms_m": rms,
            "loo_error_m": float(cal.get("fit", {}).get("cross_validation_error_m", float("nan"))),
            "duration_s": _path_duration(folder / "path.csv")}


def _path_duration(path: Path) -> float:
    """Last minus first time of path.csv (its first column, s), reading only its ends."""
    with open(path, "rb") as f:
        first = None
        header_seen = False
        for raw in f:
            if raw.startswith(b"#"):
                continue
            if not header_seen:
                header_seen = True
                continue
            first = float(raw.split(b",", 1)[0])
            break
        f.seek(0, 2)
        size = f.tell()
        f.seek(max(0, size - 4096))
        last_line = f.read().rstrip(b"\n").rsplit(b"\n", 1)[-1]
    if first is None:
        return float("nan")
    return float(last_line.split(b",", 1)[0]) - first


def _failure_line(e: BaseException) -> str:
    import click

    from ..cli import error_line

    if isinstance(e, (NavinterpError, OSError, click.ClickException)):
        return error_line(e)
    # not an input error: a bug, which `run` would show with a traceback; here it stays one line
    return "navinterp: internal error (please report it): " + " ".join(f"{type(e).__name__}: {e}".split())


def run_task(task: Task) -> dict[str, Any]:
    """Run (or skip) one recording; its summary row: name, recording, status, the figures of
    `set_summary`, run_time_s (this batch's wall time on it), error and report (relative link)."""
    from ..estimate.cli import solve_and_write

    start = time.perf_counter()
    row: dict[str, Any] = {"name": task.name, "recording": task.recording, "status": STATUS_FAILED,
                           "method": "", "fixes": None, "residual_rms_m": float("nan"),
                           "loo_error_m": float("nan"), "duration_s": float("nan"), "error": "", "report": ""}
    folder = Path(task.output)
    try:
        if not task.force and up_to_date(task):
            row["status"] = STATUS_SKIPPED
        else:
            solve_and_write(output=folder, make_report=task.report, **task.params)
            row["status"] = STATUS_OK
        row.update(set_summary(folder))
        if (folder / REPORT).is_file():
            row["report"] = f"{task.name}/{REPORT}"
    except Exception as e:  # isolated: this recording fails, the batch goes on
        row["status"] = STATUS_FAILED
        row["error"] = _failure_line(e)
    row["run_time_s"] = time.perf_counter() - start
    return row


def warm_up() -> None:
    """Import what every recording needs once per worker process, not per recording: the
    estimation, export and report modules, and plotly's figure machinery (whose classes load on
    first use; a first report would pay ~1.5 s of imports), pyarrow's CSV writing."""
    import importlib
    import pkgutil

    from .. import attitude, estimate, export, readers, report

    for pkg in (readers, estimate, attitude, export, report):
        for info in pkgutil.iter_modules(pkg.__path__, pkg.__name__ + "."):
            importlib.import_module(info.name)
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fig = make_subplots(rows=2, cols=1, shared_xaxes=True)
    fig.add_trace(go.Scatter(x=[0.0, 1.0], y=[0.0, 1.0], mode="lines+markers", fill="toself",
                             line={"shape": "hv"}, marker={"size": 2},
                             error_y={"array": [0.1, 0.1]}), row=1, col=1)
    fig.update_layout(title="warm-up", template="plotly_white", xaxis_title="t [s]",
                      yaxis={"title": "m", "scaleanchor": "x"}, margin={"l": 1}, height=100, legend={"x": 0})
    fig.to_json()
    import pyarrow as pa
    import pyarrow.csv
    import pyarrow.parquet
    import tomli_w  # noqa: F401

    pa.array([0.0], from_pandas=True)  # the CSV writer's path: loads pyarrow's pandas shim when pandas is there
