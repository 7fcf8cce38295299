"""One self-contained HTML report of a Solution (plotly.js embedded: it works offline).

Plots, each in a `<div>` with a stable id: `plan-view` (path, fixes, withheld reference points or
the reference trajectory, 1σ ellipses), `position-time`, `velocity-time`, `attitude-time`
(roll/pitch/yaw, degrees), `sensor-errors` (parameters over time, when the solution's metadata has
`parameter_history`), `residuals`, `magnetic-disturbance` (when flagged), `error-time` (when a
reference is given); tables `parameters` and `error-stats`. When plotly has drawn every plot the
`<body>` gets `data-rendered="N"` (N plots).

`metadata["parameter_history"]`, where a method gives it: `{"t": (M,) s, "values": {name: (M,)},
"sigmas": {name: (M,)}}` in the parameters' units.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..export.path import frame_description, magnetic_disturbance, plan_axis_labels
from ..model import Recording, Reference
from ..solution import Solution
from .stats import error_statistics, euler_degrees, reference_errors, sigma_coverage

AXES = ("x", "y", "z")
COLORS = {"path": "#1f77b4", "extrapolated": "#d62728", "fix": "#000000", "reference": "#2ca02c",
          "ellipse": "rgba(31,119,180,0.35)"}
SPARSE_REFERENCE = 200  # a reference with at most this many samples is drawn as points


def ellipse_every(n: int, target: int = 60) -> int:
    """Draw an ellipse at every k-th sample: about `target` ellipses along the path."""
    return max(1, n // target)


def ellipses(position: np.ndarray, sigma: np.ndarray, every: int, n_vertices: int = 33):
    """x, y of 1σ ellipses (axis-aligned: per-axis σ, no x–y covariance) at every `every`-th sample
    with finite x, y and σ; ellipses separated by NaN. Returns (x, y, number of ellipses)."""
    idx = np.arange(0, len(position), every)
    ok = np.isfinite(position[idx, :2]).all(axis=1) & np.isfinite(sigma[idx, :2]).all(axis=1)
    idx = idx[ok]
    a = np.linspace(0, 2 * np.pi, n_vertices)
    ex = position[idx, 0, None] + sigma[idx, 0, None] * np.cos(a)[None, :]
    ey = position[idx, 1, None] + sigma[idx, 1, None] * np.sin(a)[None, :]
    gap = np.full((len(idx), 1), np.nan)
    return np.hstack([ex, gap]).ravel(), np.hstack([ey, gap]).ravel(), len(idx)


# Beyond this many samples a trace is drawn at every k-th sample (the statistics use them all): a
# 37-hour path would otherwise make a report of gigabytes that no browser opens.
MAX_DISPLAY_POINTS = 20_000


def display_indices(n: int, max_points: int = MAX_DISPLAY_POINTS) -> np.ndarray:
    """Every k-th index of n samples (and the last) so that at most about `max_points` are drawn."""
    k = max(1, int(np.ceil(n / max_points)))
    return np.unique(np.append(np.arange(0, n, k), n - 1)) if n else np.zeros(0, dtype=int)


def display_view(sol: Solution) -> Solution:
    """The solution at the samples that are drawn (unchanged when it is short)."""
    from dataclasses import replace

    idx = display_indices(len(sol.t))
    if len(idx) == len(sol.t):
        return sol

    def pick(a):
        return None if a is None else np.asarray(a)[idx]

    meta = dict(sol.metadata)
    if meta.get("magnetic_disturbance") is not None:
        meta["magnetic_disturbance"] = pick(meta["magnetic_disturbance"])
    meta["display_every"] = int(idx[1] - idx[0])
    return replace(sol, t=sol.t[idx], position=sol.position[idx], position_sigma=sol.position_sigma[idx],
                   velocity=pick(sol.velocity), attitude=pick(sol.attitude), metadata=meta)


def _f32(a: np.ndarray) -> np.ndarray:
    """Display precision: float32 halves the embedded data; the exports keep float64."""
    return np.asarray(a, dtype=np.float32)


def plan_view(sol: Solution, reference: Reference | None, every: int | None = None):
    import plotly.graph_objects as go

    fig = go.Figure()
    pos, ext = sol.position, sol.extrapolated
    interp = np.flatnonzero(~ext)
    k = every or ellipse_every(len(sol.t))
    ex, ey, n_ell = ellipses(pos, sol.position_sigma, k)
    if n_ell:
        fig.add_trace(go.Scatter(x=_f32(ex), y=_f32(ey), mode="lines", name=f"1σ ellipses (every {k} samples)",
                                 line={"color": COLORS["ellipse"], "width": 1, "simplify": False},
                                 hoverinfo="skip", connectgaps=False))
    if reference is not None and reference.position is not None:
        rp = reference.position
        if len(reference) <= SPARSE_REFERENCE:
            fig.add_trace(go.Scatter(x=rp[:, 0], y=rp[:, 1], mode="markers", name="withheld reference points",
                                     marker={"symbol": "diamond-open", "size": 10, "color": COLORS["reference"]},
                                     text=[f"t = {t:.3f} s" for t in reference.t]))
        else:
            fig.add_trace(go.Scatter(x=_f32(rp[:, 0]), y=_f32(rp[:, 1]), mode="lines", name="reference trajectory",
                                     line={"color": COLORS["reference"], "width": 1.5, "dash": "dot"}))
    fig.add_trace(go.Scatter(x=_f32(pos[interp, 0]), y=_f32(pos[interp, 1]), mode="lines",
                             name="path (between fixes)", line={"color": COLORS["path"], "width": 2,
                                                                "simplify": False}))
    if ext.any():
        j = np.flatnonzero(ext)
        j = np.concatenate([[j[0] - 1], j]) if j[0] > 0 else j
        fig.add_trace(go.Scatter(x=_f32(pos[j, 0]), y=_f32(pos[j, 1]), mode="lines", name="path (extrapolated)",
                                 line={"color": COLORS["extrapolated"], "width": 2, "dash": "dash",
                                       "simplify": False}))
    f = sol.fixes
    fig.add_trace(go.Scatter(x=f.position[:, 0], y=f.position[:, 1], mode="markers", name="fixes",
                             marker={"symbol": "x", "size": 10, "color": COLORS["fix"]},
                             text=[f"fix {i}: t = {t:.3f} s" for i, t in enumerate(f.t)]))
    xlabel, ylabel = plan_axis_labels(sol.frame_name)
    fig.update_layout(title=f"Plan view ({frame_description(sol.frame_name)})", xaxis_title=xlabel,
                      yaxis_title=ylabel, yaxis={"scaleanchor": "x", "scaleratio": 1}, height=600)
    return fig


def _time_axes_figure(sol: Solution, title: str, series: list[tuple[str, np.ndarray, np.ndarray | None]],
                      unit: str, disturbed: np.ndarray | None = None, extra=None):
    """One row per series: (label, values, 1σ or None) against t."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fig = make_subplots(rows=len(series), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    t = _f32(sol.t)
    for r, (label, v, s) in enumerate(series, start=1):
        if s is not None and np.isfinite(s).any():
            fig.add_trace(go.Scatter(x=np.concatenate([t, t[::-1]]), y=_f32(np.concatenate([v + s, (v - s)[::-1]])),
                                     fill="toself", fillcolor="rgba(31,119,180,0.2)", line={"width": 0},
                                     name=f"{label} ±1σ", hoverinfo="skip", showlegend=False), row=r, col=1)
        fig.add_trace(go.Scatter(x=t, y=_f32(v), mode="lines", name=label, line={"color": COLORS["path"]}), row=r,
                      col=1)
        if extra is not None:
            extra(fig, r)
        fig.update_yaxes(title_text=f"{label} [{unit}]", row=r, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(series), col=1)
    _shade(fig, sol, disturbed)
    fig.update_layout(title=title, height=170 * len(series) + 120, showlegend=False)
    return fig


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def _shade(fig, sol: Solution, disturbed: np.ndarray | None, limit: int = 200) -> None:
    """Grey bands after the last fix (extrapolated) and orange ones where the magnetometer is disturbed."""
    if sol.extrapolated.any():
        fig.add_vrect(x0=sol.last_fix_time, x1=float(sol.t[-1]), fillcolor="rgba(214,39,40,0.08)", line_width=0)
    if disturbed is not None:
        spans = _intervals(disturbed)
        if len(spans) <= limit:
            for a, b in spans:
                fig.add_vrect(x0=float(sol.t[a]), x1=float(sol.t[b]), fillcolor="rgba(255,127,14,0.2)", line_width=0)


def _fix_markers(sol: Solution, axis: int):
    import plotly.graph_objects as go

    f = sol.fixes
    ok = np.isfinite(f.position[:, axis])

    def add(fig, row):
        if row - 1 == axis and ok.any():
            fig.add_trace(go.Scatter(x=f.t[ok], y=f.position[ok, axis], mode="markers", name="fixes",
                                     marker={"symbol": "x", "size": 9, "color": COLORS["fix"]}), row=row, col=1)
    return add


def residual_figure(sol: Solution):
    import plotly.graph_objects as go

    fig = go.Figure()
    f = sol.fixes
    for j, a in enumerate(AXES):
        r = sol.residuals[:, j]
        ok = np.isfinite(r)
        if ok.any():
            s = f.sigma[ok, j]
            fig.add_trace(go.Scatter(x=f.t[ok], y=r[ok], mode="markers", name=f"{a}",
                                     error_y={"type": "data", "array": np.where(np.isfinite(s), s, 0.0)}))
    fig.update_layout(title="Residuals at the fixes (fix − path; error bars: fix 1σ)", xaxis_title="t [s]",
                      yaxis_title="residual [m]", height=380)
    return fig


def history_figure(sol: Solution):
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    h = sol.metadata.get("parameter_history")
    if not h or not h.get("values"):
        return None
    names = list(h["values"])
    fig = make_subplots(rows=len(names), cols=1, shared_xaxes=True, vertical_spacing=0.03)
    t = np.asarray(h["t"], dtype=float)
    for r, name in enumerate(names, start=1):
        v = np.asarray(h["values"][name], dtype=float)
        s = np.asarray(h.get("sigmas", {}).get(name, np.zeros_like(v)), dtype=float)
        fig.add_trace(go.Scatter(x=t, y=v, mode="lines+markers", name=name,
                                 error_y={"type": "data", "array": s}), row=r, col=1)
        unit = sol.parameters[name].unit if name in sol.parameters else ""
        fig.update_yaxes(title_text=f"{name} [{unit}]", row=r, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(names), col=1)
    fig.update_layout(title="Estimated sensor errors over time", height=150 * len(names) + 120, showlegend=False)
    return fig


def error_figure(sol: Solution, reference: Reference):
    import plotly.graph_objects as go

    e = reference_errors(sol, reference)
    fig = go.Figure()
    sparse = len(reference) <= SPARSE_REFERENCE
    mode = "markers" if sparse else "lines"
    d = display_indices(len(e.t))  # drawn; the statistics use every reference sample
    for j, a in enumerate(AXES):
        if np.isfinite(e.error[:, j]).any():
            fig.add_trace(go.Scatter(x=_f32(e.t[d]), y=_f32(e.error[d, j]), mode=mode, name=f"error {a}"))
    fig.add_trace(go.Scatter(x=_f32(e.t[d]), y=_f32(e.norm[d]), mode=mode, name=f"|error| ({e.norm_axes})",
                             line={"color": "black"}, marker={"color": "black"}))
    if sol.extrapolated.any():
        fig.add_vrect(x0=sol.last_fix_time, x1=float(sol.t[-1]), fillcolor="rgba(214,39,40,0.08)", line_width=0)
    fig.update_layout(title="Error against the reference (path − reference)", xaxis_title="t [s]",
                      yaxis_title="error [m]", height=420)
    return fig, e


def _sensor_figure(sol: Solution, recording: Recording):
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    chans = [c for c in ("accelerometer", "gyroscope", "magnetometer") if c in recording]
    if not chans:
        return None
    fig = make_subplots(rows=len(chans), cols=1, shared_xaxes=True, vertical_spacing=0.05)
    d = display_indices(len(recording.t))
    t = _f32(recording.t[d])
    for r, name in enumerate(chans, start=1):
        ch = recording[name]
        data = ch.data.reshape(len(ch), -1)[d]
        for j, ax in enumerate(ch.axes or ("",)):
            fig.add_trace(go.Scatter(x=t, y=_f32(data[:, j]), mode="lines", name=f"{name} {ax}"), row=r, col=1)
        fig.update_yaxes(title_text=f"{name} [{ch.unit}] (body)", row=r, col=1)
    fig.update_xaxes(title_text="t [s]", row=len(chans), col=1)
    fig.update_layout(title="Sensor data (body frame)", height=220 * len(chans) + 100)
    return fig


def _table(headers: list[str], rows: list[list[str]], table_id: str) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers) if any(headers) else ""
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    thead = f"<thead><tr>{head}</tr></thead>" if head else ""
    return f'<table id="{table_id}">{thead}<tbody>{body}</tbody></table>'


def parameter_rows(sol: Solution) -> list[list[str]]:
    rows = []
    for p in sol.parameters.values():
        src = p.source if p.source != "fixes+prior" else f"fixes+prior ({p.information:.0%} from fixes)"
        prior = "" if p.prior_mean is None else f"{p.prior_mean:.6g} ± {p.prior_sigma:.3g}"
        rows.append([p.name, f"{p.value:.6g}", f"{p.sigma:.3g}", p.unit, src, prior, p.description])
    return rows


def write_report(solution: Solution, path: str | Path, recording: Recording | None = None,
                 reference: Reference | None = None, title: str | None = None,
                 ellipse_step: int | None = None) -> Path:
    """Write the report of `solution` (see the module text) to `path`. `reference`: a truth
    trajectory (many samples: drawn as a line) or withheld reference points (at most 200: drawn as
    points, each listed with its error). `ellipse_step`: a 1σ ellipse every that many samples
    (default: about 60 along the path). Returns the path."""
    import plotly.offline

    path = Path(path)
    full = solution
    sol = display_view(full)  # what is drawn; statistics below use `full`
    title = title or f"navinterp report: {sol.method}"
    disturbed = magnetic_disturbance(sol)
    plots: list[tuple[str, Any]] = [("plan-view", plan_view(sol, reference, ellipse_step))]
    sig = sol.position_sigma
    plots.append(("position-time", _time_axes_figure(
        sol, f"Position over time ({sol.frame_name}; band ±1σ; red: extrapolated, orange: magnetic disturbance)",
        [(a, sol.position[:, j], sig[:, j]) for j, a in enumerate(AXES)], "m", disturbed,
        extra=lambda fig, row: _fix_markers(sol, row - 1)(fig, row))))
    sections: dict[str, str] = {}
    if sol.velocity is not None:
        plots.append(("velocity-time", _time_axes_figure(
            sol, f"Velocity over time ({sol.frame_name})", [(f"v{a}", sol.velocity[:, j], None)
                                                            for j, a in enumerate(AXES)], "m/s", disturbed)))
    else:
        sections["velocity-time"] = "<p>This method gives no velocity.</p>"
    if sol.attitude is not None:
        eul = euler_degrees(sol.attitude)
        ok = np.isfinite(eul[:, 2])
        eul[ok, 2] = np.degrees(np.unwrap(np.radians(eul[ok, 2])))  # no jumps at ±180°
        plots.append(("attitude-time", _time_axes_figure(
            sol, "Attitude over time (body → ENU; roll, pitch, yaw = rotations about x, y, z; degrees; yaw unwrapped)",
            [(n, eul[:, j], None) for j, n in enumerate(("roll", "pitch", "yaw"))], "deg", disturbed)))
    else:
        sections["attitude-time"] = "<p>This method has no attitude (a parallel board keeps the frame's axes).</p>"
    hist = history_figure(sol)
    if hist is not None:
        plots.append(("sensor-errors", hist))
    plots.append(("residuals", residual_figure(sol)))
    if disturbed is not None:
        import plotly.graph_objects as go

        fig = go.Figure(go.Scatter(x=_f32(sol.t), y=disturbed.astype(np.int8), mode="lines", line={"shape": "hv"},
                                   name="disturbed"))
        fig.update_layout(title=f"Magnetic disturbance flags ({int(disturbed.sum())} of {len(disturbed)} samples)",
                          xaxis_title="t [s]", yaxis={"title": "disturbed (1 = yes)", "tickvals": [0, 1]},
                          height=260)
        plots.append(("magnetic-disturbance", fig))
    stats_html = ""
    if reference is not None and reference.position is not None:
        fig, e = error_figure(full, reference)
        plots.append(("error-time", fig))
        stats_html = _stats_html(full, reference, e)
    if recording is not None:
        fig = _sensor_figure(sol, recording)
        if fig is not None:
            plots.append(("sensor-data", fig))

    specs = []
    for pid, fig in plots:
        fig.update_layout(template="plotly_white", margin={"l": 70, "r": 20, "t": 60, "b": 50})
        specs.append(f'{{"id": {json.dumps(pid)}, "fig": {fig.to_json()}}}')
    spec_js = "[" + ",\n".join(specs) + "]"
    spec_js = spec_js.replace("</", "<\\/")

    def div(pid: str) -> str:
        if pid in sections:
            return f'<section><h2>{pid}</h2><div id="{pid}" class="note">{sections[pid]}</div></section>'
        return f'<div id="{pid}" class="plot"></div>' if any(p == pid for p, _ in plots) else ""

    finite = full.residuals[np.isfinite(full.residuals)]
    drawn = (f"; plots drawn at every {sol.metadata['display_every']}th sample"
             if "display_every" in sol.metadata else "")
    summary = [
        ["method", full.method], ["frame", frame_description(full.frame_name)],
        ["samples", f"{len(full.t)} (t = {full.t[0]:.3f} .. {full.t[-1]:.3f} s){drawn}"],
        ["fixes", f"{len(full.fixes)}; last at {full.last_fix_time:.3f} s; {int(full.extrapolated.sum())} samples "
                  "extrapolated after it"],
        ["residual rms at fixes", f"{sol.residual_rms():.4g} m (max |residual| "
                                  f"{(np.abs(finite).max() if finite.size else float('nan')):.4g} m)"],
    ]
    if recording is not None and recording.metadata.get("source"):
        summary.append(["recording", str(recording.metadata["source"])])
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in sol.notes)
    body = f"""
<h1>{html.escape(title)}</h1>
{_table(["", ""], summary, "summary")}
{f"<ul id='notes'>{notes}</ul>" if notes else ""}
{div("plan-view")}
{div("position-time")}
{div("velocity-time")}
{div("attitude-time")}
<h2>Estimated sensor errors and calibration</h2>
{_table(["parameter", "value", "sigma", "unit", "source", "prior", "description"], parameter_rows(sol), "parameters")}
{div("sensor-errors")}
{div("residuals")}
{div("magnetic-disturbance")}
{stats_html}
{div("error-time")}
{div("sensor-data")}
<p class="foot">navinterp {html.escape(__version__)}; units: t s, positions m, velocities m/s, angles degrees.</p>
"""
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }}
td, th {{ border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }}
.plot {{ margin: 1em 0; }} .foot {{ color: #777; font-size: 0.8em; }}
</style>
<script type="text/javascript">{plotly.offline.get_plotlyjs()}</script>
</head><body>
{body}
<script type="text/javascript">
(function () {{
  var specs = {spec_js};
  var config = {{responsive: true, displaylogo: false}};
  Promise.all(specs.map(function (s) {{
    return Plotly.newPlot(s.id, s.fig.data, s.fig.layout, config);
  }})).then(function () {{ document.body.setAttribute("data-rendered", String(specs.length)); }},
            function (e) {{ document.body.setAttribute("data-render-error", String(e)); }});
}})();
</script>
</body></html>
"""
    from ..export.atomic import write_text

    return write_text(path, page)


def _stats_html(sol: Solution, reference: Reference, e) -> str:
    st = error_statistics(e, sol)
    rows = []
    for span in ("all", "interpolated", "extrapolated"):
        s = st[span]
        if s["n"]:
            rows.append([span, str(s["n"]), f"{s['rms']:.4g}", f"{s['median']:.4g}", f"{s['max']:.4g}"])
    out = ("<h2>Error against the reference</h2>"
           f"<p>|error| over {html.escape(e.norm_axes)}, m, at the reference times within the path.</p>"
           + _table(["span", "n", "RMS [m]", "median [m]", "max [m]"], rows, "error-stats"))
    c = sigma_coverage(e, sol)
    if c["n"]:
        nees = ", ".join(f"{'xyz'[a]} {v:.3g}" for a, v in enumerate(c["nees"]) if np.isfinite(v))
        out += ("<h3>Coverage of σ</h3><p>How often the reference lies within the path's σ (per axis, "
                f"{c['n']} values; 68.3 %, 95.4 %, 99.7 % when σ is right) and the NEES per axis (mean of "
                "(error/σ)², 1 when σ is right).</p>"
                + _table(["within 1σ", "within 2σ", "within 3σ", "NEES per axis"],
                         [[f"{c['within_1']:.1%}", f"{c['within_2']:.1%}", f"{c['within_3']:.1%}", nees]],
                         "sigma-coverage"))
    if len(reference) <= SPARSE_REFERENCE:
        pts = [[f"{t:.3f}", *(f"{v:.4g}" for v in err), f"{n:.4g}", "yes" if x else "no"]
               for t, err, n, x in zip(e.t, e.error, e.norm, e.t > sol.last_fix_time, strict=True)]
        out += ("<h3>At the withheld reference points</h3>"
                + _table(["t [s]", "error x [m]", "error y [m]", "error z [m]", "|error| [m]", "extrapolated"],
                         pts, "reference-points"))
    return out
