"""The `navinterp` command line. Units are stated in every option's help."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click
import numpy as np

from . import __version__
from .errors import NavinterpError
from .readers import FORMATS


class _Progress:
    """A tqdm bar over bytes that appears only when reading takes more than a second."""

    def __init__(self, label: str):
        from tqdm import tqdm

        self.bar = tqdm(total=0, unit="B", unit_scale=True, desc=label, delay=1.0, leave=False,
                        disable=None, file=sys.stderr)

    def __call__(self, done: int, total: int) -> None:
        if total and self.bar.total != total:
            self.bar.total = total
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def _unit_pairs(ctx, param, values):
    out = {}
    for v in values:
        key, sep, unit = v.partition("=")
        if not sep or not key or not unit:
            raise click.BadParameter(f"{v!r} is not NAME=UNIT (e.g. acc=g)", ctx=ctx, param=param)
        out[key.strip()] = unit.strip()
    return out or None


# the smallest standard deviation of a position taken seriously: below it the least-squares weights
# (1/sigma^2) overflow the conditioning of every fit
MIN_SIGMA_M = 1e-6


def check_sigma(value: float | None, name: str) -> float | None:
    """A standard deviation option: finite, > 0 and not absurdly small (>= 1e-6 m)."""
    if value is None:
        return None
    if not (math.isfinite(value) and value >= MIN_SIGMA_M):
        raise click.BadParameter(f"{value!r} m: a standard deviation must be finite and at least {MIN_SIGMA_M:g} m",
                                 param_hint=name)
    return value


def _finite_positive(limit: float, unit: str):
    """A click callback for a positive finite option up to `limit`."""

    def check(ctx, param, value):
        if value is not None and not (math.isfinite(value) and 0 < value <= limit):
            raise click.BadParameter(f"{value!r} {unit}: must be a finite number > 0 and at most {limit:g} {unit}",
                                     ctx=ctx, param=param)
        return value

    return check


MAX_RATE_HZ = 1e6          # no inertial logger samples faster
MAX_DURATION_S = 1e8       # three years


def parse_origin_option(text: str | None):
    """`--origin LAT,LON[,H]` as a LocalFrame (degrees in range, finite height), or None."""
    from .model import LocalFrame

    if text is None:
        return None
    try:
        parts = [float(v) for v in text.split(",")]
        if len(parts) not in (2, 3) or any("_" in v for v in text.split(",")):
            raise ValueError
    except ValueError:
        raise click.BadParameter(f"{text!r} is not LAT,LON or LAT,LON,H", param_hint="--origin") from None
    try:
        return LocalFrame(*parts)
    except NavinterpError as e:
        raise click.BadParameter(str(e), param_hint="--origin") from None


def reader_options(fn):
    """Options shared by every command that reads a recording."""
    opts = [
        click.option("--format", "fmt", type=click.Choice(sorted(FORMATS)), default=None,
                     help="Input format (default: detected from the file's content)."),
        click.option("--rate", type=float, default=None, callback=_finite_positive(MAX_RATE_HZ, "Hz"),
                     help="Sample rate in Hz, for logs without time stamps (board log)."),
        click.option("--duration", type=float, default=None, callback=_finite_positive(MAX_DURATION_S, "s"),
                     help="Recording duration in s, for logs without time stamps: dt = duration / samples."),
        click.option("--board", type=click.Path(dir_okay=False, path_type=Path), default=None,
                     help="Board description TOML (default: the thesis board)."),
        click.option("--unit", "units", multiple=True, callback=_unit_pairs,
                     help="Unit of a generic-CSV column or channel prefix the header lacks, NAME=UNIT "
                          "(e.g. acc=g, gyr=deg/s, t=ms); repeatable."),
        click.option("--sensor", default=None, help="Which sensor of a multi-sensor file (gaitmap: "
                     "left_sensor or right_sensor)."),
        click.option("--skip-bad-lines", is_flag=True,
                     help="Drop malformed lines and report them, instead of stopping at the first ones."),
    ]
    for o in reversed(opts):
        fn = o(fn)
    return fn


# CLI option name of each reader keyword, for messages.
_OPTION_NAMES = {"rate": "--rate", "duration": "--duration", "board": "--board", "units": "--unit",
                 "sensor": "--sensor", "on_bad_line": "--skip-bad-lines"}


def load(path: Path, fmt, skip_bad_lines=False, **given):
    """Read a recording with the options the user gave. An option the format's reader does not take
    is a usage error, not silently ignored."""
    import inspect

    from . import readers

    name = fmt or readers.detect_format(path)
    reader = FORMATS[name].read
    params = inspect.signature(reader).parameters
    options = {k: v for k, v in given.items() if v is not None}
    if skip_bad_lines:
        options["on_bad_line"] = "skip"
    unsupported = [_OPTION_NAMES.get(k, k) for k in options if k not in params]
    if unsupported:
        raise click.UsageError(f"{path} is {name}; {', '.join(unsupported)} does not apply to that format")
    progress = None
    if "progress" in params:
        progress = options["progress"] = _Progress(path.name)
    try:
        return readers.read(path, format=name, **options)
    finally:
        if progress is not None:
            progress.close()


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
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
    ranges, saturated samples, malformed lines, fixes and reference found."""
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
    click.echo("channels:")
    for name, ch in rec.channels.items():
        axes = ch.axes or ("",)
        data = ch.data.reshape(len(ch.data), -1)
        for j, ax in enumerate(axes):
            col = data[:, j]
            finite = col[np.isfinite(col)]
            label = f"{name}" + (f".{ax}" if ax else "")
            if finite.size:
                rng = f"{finite.min():12.5g} .. {finite.max():<12.5g} {ch.unit}"
            else:
                rng = "no finite values"
            nan = col.size - finite.size
            extra = f"  ({nan} NaN)" if nan else ""
            if ch.saturated is not None:
                sat = ch.saturated.reshape(len(ch.saturated), -1)[:, j].sum()
                if sat:
                    extra += f"  SATURATED: {sat} samples at the ADC rails"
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


# Commands of later stages register here.
from .report.cli import report  # noqa: E402

main.add_command(report)
from .estimate.cli import run_command  # noqa: E402

main.add_command(run_command)
from .calibration.cli import calibrate  # noqa: E402

main.add_command(calibrate)
from .sim.cli import simulate  # noqa: E402

main.add_command(simulate)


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
    permission, a full disk) and usage errors end in one line naming the file or option, exit code 2."""
    try:
        main(args=argv, standalone_mode=False)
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
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
