"""What a batch leaves beside the recordings' folders: `summary.csv` (one line per recording) and
`index.html` (the same table, each name linking its report, and one overview figure: residual rms
and cross-validation error per recording). index.html embeds plotly.js as the reports do, so it
works offline; both files are written atomically."""

from __future__ import annotations

import csv
import html
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

from .. import __version__
from ..export.atomic import write_text

# (summary.csv header, row key); units in brackets as in navinterp's other CSV files
COLUMNS = (("name", "name"), ("recording", "recording"), ("status", "status"), ("method", "method"),
           ("fixes", "fixes"), ("residual_rms[m]", "residual_rms_m"), ("loo_error[m]", "loo_error_m"),
           ("duration[s]", "duration_s"), ("run_time[s]", "run_time_s"), ("error", "error"))


def _cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""  # not computed (a failed recording; no cross-validation)
    if isinstance(v, float):
        return repr(v)
    return str(v)


def summary_text(rows: Sequence[dict[str, Any]]) -> str:
    """summary.csv's text: a header, then one line per recording in the manifest's order."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([h for h, _ in COLUMNS])
    for r in rows:
        w.writerow([_cell(r.get(k)) for _, k in COLUMNS])
    return buf.getvalue()


def write_summary(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    return write_text(path, summary_text(rows))


def to_dataframe(rows: Sequence[dict[str, Any]]):
    """The summary as a pandas DataFrame, columns as in summary.csv (NaN where not computed)."""
    import pandas as pd

    data = {h: [r.get(k) for r in rows] for h, k in COLUMNS}
    frame = pd.DataFrame(data)
    frame["fixes"] = frame["fixes"].astype("Int64")  # missing for a failed recording
    for h in ("residual_rms[m]", "loo_error[m]", "duration[s]", "run_time[s]"):
        frame[h] = frame[h].astype(float)
    return frame


def overview_figure(rows: Sequence[dict[str, Any]]):
    """Residual rms at the fixes and (where auto cross-validated) its score at withheld fixes, per
    recording, on a log axis: the recordings whose fit stands out are seen at a glance."""
    import plotly.graph_objects as go

    ok = [r for r in rows if r["status"] != "failed"]
    names = [r["name"] for r in ok]
    fig = go.Figure()
    for key, label in (("residual_rms_m", "residual rms at the fixes"),
                       ("loo_error_m", "cross-validation error (withheld fixes)")):
        y = [r.get(key) if isinstance(r.get(key), float) and math.isfinite(r[key]) and r[key] > 0 else None
             for r in ok]
        if any(v is not None for v in y):
            fig.add_trace(go.Scatter(x=names, y=y, mode="markers", name=label,
                                     customdata=[r["method"] for r in ok],
                                     hovertemplate="%{x}: %{y:.4g} m (%{customdata})<extra>" + label + "</extra>"))
    n_failed = len(rows) - len(ok)
    fig.update_layout(title=f"{len(rows)} recordings: {len(ok)} with a path, {n_failed} failed",
                      xaxis_title="recording", yaxis={"title": "m", "type": "log"}, template="plotly_white",
                      margin={"l": 70, "r": 20, "t": 60, "b": 120}, height=480)
    return fig


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def index_html(rows: Sequence[dict[str, Any]]) -> str:
    import plotly.offline

    head = ["name (its report)", "recording", "status", "method", "fixes", "residual rms (m)",
            "cross-validation error (m)", "duration (s)", "run time (s)", "error"]
    lines = []
    for r in rows:
        name = html.escape(r["name"])
        link = f'<a href="{html.escape(quote(r["report"]))}">{name}</a>' if r.get("report") else name
        cells = [link, html.escape(r["recording"]), html.escape(r["status"]), html.escape(r.get("method") or ""),
                 _fmt(r.get("fixes")),
                 _fmt(r.get("residual_rms_m")), _fmt(r.get("loo_error_m")), _fmt(r.get("duration_s"), 6),
                 _fmt(r.get("run_time_s"), 3), html.escape(r.get("error") or "")]
        cls = ' class="failed"' if r["status"] == "failed" else ""
        lines.append(f"<tr{cls}>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    fig = overview_figure(rows).to_json().replace("</", "<\\/")
    n_failed = sum(r["status"] == "failed" for r in rows)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>navinterp batch: {len(rows)} recordings</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em auto; max-width: 1300px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }}
td, th {{ border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }}
tr.failed td {{ background: #fde8e8; }} .foot {{ color: #777; font-size: 0.8em; }}
</style>
<script type="text/javascript">{plotly.offline.get_plotlyjs()}</script>
</head><body>
<h1>navinterp batch: {len(rows)} recordings, {n_failed} failed</h1>
<div id="overview"></div>
<table id="summary"><thead><tr>{"".join(f"<th>{h}</th>" for h in head)}</tr></thead>
<tbody>
{chr(10).join(lines)}
</tbody></table>
<p class="foot">navinterp {html.escape(__version__)}; the same figures are in summary.csv. Each name links its
report (report.html in its folder).</p>
<script type="text/javascript">
(function () {{
  var fig = {fig};
  Plotly.newPlot("overview", fig.data, fig.layout, {json.dumps({"responsive": True, "displaylogo": False})})
    .then(function () {{ document.body.setAttribute("data-rendered", "1"); }},
          function (e) {{ document.body.setAttribute("data-render-error", String(e)); }});
}})();
</script>
</body></html>
"""


def write_index(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    return write_text(path, index_html(rows))
