"""The `navinterp` command line. Units are stated in every option's help.

The subcommands of later stages (run, calibrate, report, simulate) live in their stages' `cli`
modules and are imported only when called (`_LazyGroup`): `navinterp --help` and `navinterp info`
do not load scipy, the estimators or the simulator."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from . import __version__
from .cli_options import load, reader_options
from .errors import NavinterpError, interrupt_again_when_unraisable

__all__ = ["load", "main", "reader_options", "run"]

# name -> (module, attribute, the command's one-line help as `navinterp --help` lists it; a test
# checks it against the command's own)
LAZY_COMMANDS = {
    "run": ("navinterp.estimate.cli", "run_command",
            "Reconstruct the path between the fixes with the sensor calibration solved from them, and carry "
            "it past the last fix."),
    "calibrate": ("navinterp.calibration.cli", "calibrate",
                  "Calibrate KIND from static recordings (temperature, accelerometer, gyro) or a free rotation "
                  "(magnetometer); coefficients and standard errors go into OUTPUT."),
    "report": ("navinterp.report.cli", "report",
               "Write one self-contained HTML report (works offline) of a solution DIRECTORY holding path.csv, "
               "residuals.csv and calibration.json (as navinterp's write_solution writes them)."),
    "orient": ("navinterp.attitude.cli", "orient_command",
               "Write the attitude of RECORDING (body -> ENU) per sample to OUTPUT: quaternion, Euler angles, "
               "gyro offset and magnetometer weight, units and frames in the header."),
    "simulate": ("navinterp.sim.cli", "simulate",
                 "Simulate PRESET: writes board.log (thesis board) or imu.csv (MEMS), fixes.csv (t s, x y z m "
                 "ENU, sigma m) with fixes_truth.csv, truth.csv (position m, velocity m/s, quaternion body->ENU, "
                 "body rate rad/s, specific force m/s^2) and params.json (every error parameter)."),
    "batch": ("navinterp.batch.cli", "batch_command",
              "Run many recordings (a CSV or TOML manifest, or a glob) in parallel, locally or on a Dask cluster: "
              "each one's outputs as `run` writes them in DIR/NAME, then DIR/summary.csv and DIR/index.html."),
}


class _LazyGroup(click.Group):
    """A group whose commands in `LAZY_COMMANDS` are imported when called, not at start-up."""

    def list_commands(self, ctx):
        return sorted([*super().list_commands(ctx), *LAZY_COMMANDS])

    def get_command(self, ctx, name):
        if name in LAZY_COMMANDS and name not in self.commands:
            import importlib

            module, attr, _ = LAZY_COMMANDS[name]
            self.add_command(getattr(importlib.import_module(module), attr), name)
        return super().get_command(ctx, name)

    def format_commands(self, ctx, formatter):
        rows = []
        width = max(len(n) for n in self.list_commands(ctx))
        limit = formatter.width - 6 - width
        for name in self.list_commands(ctx):
            if name in LAZY_COMMANDS and name not in self.commands:
                rows.append((name, click.utils.make_default_short_help(LAZY_COMMANDS[name][2], limit)))
            else:
                cmd = self.commands[name]
                if not cmd.hidden:
                    rows.append((name, cmd.get_short_help_str(limit)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="navinterp")
def main():
    """navinterp: the path travelled, from inertial and magnetic sensor logs and a few known positions.

    Units: time s, acceleration m/s^2, angular rate rad/s, magnetic field uT (or raw counts),
    temperature degC, positions m in a local ENU frame (x east, y north, z up).
    """


@main.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@reader_options
def info(file, fmt, **reader_opts):
    """Describe a recording: format, duration (s), sample rate (Hz) and jitter, channels with their
    ranges, saturated samples, malformed lines, fixes and reference found. On a fixes file (RTKLIB
    .pos, generic fixes CSV): epochs, time span, interval, quality flags, sigma distribution, gaps."""
    import numpy as np

    from .readers import fixes_file_kind

    if fmt is None and fixes_file_kind(file):
        given = [k for k, v in reader_opts.items() if v not in (None, False)]
        if given:
            raise click.UsageError(f"{file} is a fixes file; {', '.join(given)} does not apply to it")
        _info_fixes(file)
        return
    ds = load(file, fmt, **reader_opts)
    rec = ds.recording
    st = rec.rate_stats()
    m = rec.metadata
    click.echo(f"file:        {file}")
    click.echo(f"format:      {m.get('format', '?')}" + (f" (board {m['board']})" if "board" in m else ""))
    if "time_base" in m:
        click.echo(f"time base:   {m['time_base']}")
    click.echo(f"samples:     {st.n_samples}")
    click.echo(f"duration:    {st.duration_s:.3f} s")
    click.echo(f"sample rate: {st.rate_hz:.3f} Hz (median dt {st.median_dt_s * 1e3:.3f} ms, jitter (std dt) "
               f"{st.jitter_s * 1e3:.3f} ms, dt {st.min_dt_s * 1e3:.3f}..{st.max_dt_s * 1e3:.3f} ms)")
    from .model import GAP_FACTOR as RECORDING_GAP_FACTOR
    from .model import time_gaps

    gaps = time_gaps(rec.t)
    click.echo(f"gaps:        {gaps.size} longer than {RECORDING_GAP_FACTOR:g}x the median interval")
    for k in gaps[:20]:
        click.echo(f"  {float(rec.t[k + 1] - rec.t[k]):.6g} s after sample {k} (t = {float(rec.t[k]):.6g} s)")
    if gaps.size > 20:
        click.echo(f"  ... and {gaps.size - 20} more")
    click.echo("channels:")
    for name, ch in rec.channels.items():
        axes = ch.axes or ("",)
        lo, hi, n_nonfinite = _column_ranges(ch.data.reshape(len(ch.data), -1))
        sat = None
        if ch.saturated is not None:
            flags = ch.saturated.reshape(len(ch.saturated), -1)
            sat = [np.count_nonzero(flags[:, j]) for j in range(flags.shape[1])]
        for j, ax in enumerate(axes):
            label = f"{name}" + (f".{ax}" if ax else "")
            if np.isfinite(lo[j]):
                rng = f"{lo[j]:12.5g} .. {hi[j]:<12.5g} {ch.unit}"
            else:
                rng = "no finite values"
            extra = f"  ({n_nonfinite[j]} NaN)" if n_nonfinite[j] else ""
            if sat is not None and sat[j]:
                extra += f"  SATURATED: {sat[j]} samples at the ADC rails"
            click.echo(f"  {label:24s} {rng}{extra}")
    n_bad = m.get("n_bad_lines", 0)
    click.echo(f"bad lines:   {n_bad}")
    for b in m.get("bad_lines", [])[:20]:
        click.echo(f"  {b}")
    if n_bad > 20:
        click.echo(f"  ... and {n_bad - 20} more")
    if ds.fixes is not None:
        f = ds.fixes
        click.echo(f"fixes:       {len(f)} ({f.frame_name}), t = {f.t[0]:.3f} .. {f.t[-1]:.3f} s")
    else:
        click.echo("fixes:       none in this file")
    if ds.reference is not None:
        r = ds.reference
        kinds = [k for k, v in (("position", r.position), ("attitude", r.quaternion)) if v is not None]
        click.echo(f"reference:   {len(r)} samples of {' and '.join(kinds)}, t = {r.t[0]:.3f} .. {r.t[-1]:.3f} s")
    for note in ds.notes:
        click.echo(f"note:        {note}")


def _column_ranges(data):
    """Per column of (N, K) `data`: finite minimum, maximum (NaN when none) and the count of
    non-finite values. Column by column: on a C-ordered (N, 3) array numpy's axis-0 reductions are
    4× slower than three strided ones (a 3-million-line log has 12 columns of 3 M)."""
    import numpy as np

    cols = [data[:, j] for j in range(data.shape[1])]
    if np.isfinite(data).all():
        return [c.min() for c in cols], [c.max() for c in cols], [0] * len(cols)
    lo, hi, n_bad = [], [], []
    for c in cols:
        finite = c[np.isfinite(c)]
        lo.append(finite.min() if finite.size else np.nan)
        hi.append(finite.max() if finite.size else np.nan)
        n_bad.append(c.size - finite.size)
    return lo, hi, n_bad


# RTKLIB solution quality flags
RTKLIB_Q = {1: "fix", 2: "float", 3: "sbas", 4: "dgps", 5: "single", 6: "ppp"}
GAP_FACTOR = 3.0  # an interval this many times the median is listed as a gap


def _info_fixes(path: Path) -> None:
    """`navinterp info` on a fixes file."""
    import numpy as np

    from .readers import read_fixes

    f = read_fixes(path, on_bad_line="skip")
    m = f.metadata
    n = len(f)
    click.echo(f"file:        {path}")
    click.echo(f"format:      {m.get('format', '?')} (fixes)")
    click.echo(f"epochs:      {n}")
    span = f.t[-1] - f.t[0] if n else 0.0
    first = f" ({m['time_convention']}, epoch {m['epoch_gpst_text']})" if "epoch_gpst_text" in m else ""
    click.echo(f"time span:   t = {f.t[0]:.3f} .. {f.t[-1]:.3f} s ({span:.3f} s){first}")
    dt = np.diff(f.t)
    if dt.size:
        med = float(np.median(dt))
        click.echo(f"interval:    median {med:.3f} s ({1 / med:.3g} Hz), {dt.min():.3f} .. {dt.max():.3f} s")
    origin = f.geodetic_origin
    where = (f" about lat {origin.lat0:.7f}, lon {origin.lon0:.7f}, h {origin.h0:.3f} m" if origin is not None else "")
    click.echo(f"frame:       {f.frame_name}{where}")
    known = np.isfinite(f.position)
    click.echo("positions:   " + ", ".join(f"{a} {int(known[:, j].sum())}" for j, a in enumerate("xyz"))
               + f" of {n} known")
    if f.velocity is not None:
        click.echo(f"velocities:  {int(np.isfinite(f.velocity).any(axis=1).sum())} fixes state one")
    q = f.extra.get("Q")
    if q is not None:
        vals, counts = np.unique(q, return_counts=True)
        flags = [f"Q={v} ({RTKLIB_Q.get(int(v), '?')}) {c}" for v, c in zip(vals, counts, strict=True)]
        click.echo("quality:     " + ", ".join(flags))
    if "ns" in f.extra:
        click.echo(f"satellites:  {int(f.extra['ns'].min())} .. {int(f.extra['ns'].max())} "
                   f"(median {float(np.median(f.extra['ns'])):g})")
    # horizontal: sqrt(sigma_x^2 + sigma_y^2), the 2-D root-mean-square error; each where the fix gives that axis
    horiz, vert = known[:, 0] & known[:, 1], known[:, 2]
    for label, sig, has in (("sigma horiz", np.hypot(f.sigma[:, 0], f.sigma[:, 1]), horiz),
                            ("sigma vert", f.sigma[:, 2], vert)):
        sig = sig[has]
        ok = sig[np.isfinite(sig)]
        if not has.any():
            click.echo(f"{label + ':':13s}no fix gives {'x and y' if label.endswith('horiz') else 'z'}")
        elif ok.size:
            p = np.percentile(ok, [0, 50, 95, 100])
            without = f", {sig.size - ok.size} fixes state none" if ok.size < sig.size else ""
            click.echo(f"{label + ':':13s}{p[0]:.4g} / {p[1]:.4g} / {p[2]:.4g} / {p[3]:.4g} m "
                       f"(min / median / 95% / max){without}")
        else:
            click.echo(f"{label + ':':13s}none stated (the methods' --fix-sigma default applies)")
    if dt.size:
        gaps = np.flatnonzero(dt > GAP_FACTOR * np.median(dt))
        click.echo(f"gaps:        {gaps.size} longer than {GAP_FACTOR:g}x the median interval")
        for k in gaps[:20]:
            click.echo(f"  {f.t[k]:.3f} .. {f.t[k + 1]:.3f} s ({dt[k]:.3f} s)")
        if gaps.size > 20:
            click.echo(f"  ... and {gaps.size - 20} more")
    click.echo(f"bad lines:   {m.get('n_bad_lines', 0)}")
    for b in m.get("bad_lines", [])[:20]:
        click.echo(f"  {b}")


@main.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Output file: .csv or .parquet (the generic format; units in the header).")
@click.option("--fixes-output", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the file's fixes (generic fixes CSV, m in ENU).")
@reader_options
def convert(file, output, fixes_output, fmt, **reader_opts):
    """Convert a recording to the generic CSV or Parquet format (SI units, raw counts beside)."""
    from .export import write_fixes, write_recording
    from .export.atomic import check_output_file

    for target in (output, fixes_output):
        if target is not None:
            check_output_file(target)  # before the reading, not after
    if fixes_output is not None and fixes_output.resolve() == output.resolve():
        raise click.BadParameter(f"{fixes_output} is also the -o file", param_hint="--fixes-output")
    ds = load(file, fmt, **reader_opts)
    if fixes_output is not None and ds.fixes is None:
        raise click.UsageError(f"{file} holds no fixes to write (--fixes-output)")
    write_recording(ds.recording, output)
    click.echo(f"wrote {output}: {len(ds.recording)} samples, {len(ds.recording.channels)} channels")
    if fixes_output is not None:
        write_fixes(ds.fixes, fixes_output)
        click.echo(f"wrote {fixes_output}: {len(ds.fixes)} fixes")


def error_line(e: BaseException) -> str:
    """The one line an input error ends in: `navinterp: error: FILE[, line L, field F]: reason`."""
    if isinstance(e, click.ClickException):
        text = e.format_message()
    elif isinstance(e, OSError):
        name = e.filename if e.filename is not None else "?"
        text = f"{name}: {e.strerror or e}"
    else:
        text = str(e)
    return "navinterp: error: " + " ".join(text.split())


def run(argv: list[str] | None = None) -> int:
    """Entry point: navinterp's input errors, the OS errors a user can cause (a missing folder, no
    permission, a full disk) and usage errors end in one line naming the file or option, exit code 2.
    A Ctrl-C is "aborted", exit code 1, also where it lands in a callback while a module loads."""
    previous, sys.unraisablehook = sys.unraisablehook, interrupt_again_when_unraisable
    try:
        return _run(argv)
    finally:
        sys.unraisablehook = previous


def _run(argv: list[str] | None) -> int:
    try:
        rc = main(args=argv, standalone_mode=False)
    except (NavinterpError, OSError, click.UsageError, click.BadParameter, click.FileError) as e:
        click.echo(error_line(e), err=True)
        return 2
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("aborted", err=True)
        return 1
    except click.exceptions.Exit as e:
        return e.exit_code
    except click.ClickException as e:
        click.echo(error_line(e), err=True)
        return e.exit_code
    except Exception as e:
        # Ctrl-C during an import can surface wrapped (a RuntimeError from a class body's
        # __set_name__ whose cause is the KeyboardInterrupt): still an abort, not a bug
        if _interrupted(e):
            click.echo("aborted", err=True)
            return 1
        raise
    # a command that ends with ctx.exit(code) (batch: 1 when a recording failed) gives that code
    return rc if type(rc) is int else 0


def _interrupted(e: BaseException) -> bool:
    """True when a KeyboardInterrupt is among the causes or contexts of `e`."""
    seen = set()
    cur: BaseException | None = e
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, KeyboardInterrupt):
            return True
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return False


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
