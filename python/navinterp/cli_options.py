"""What the `navinterp` subcommands share: the reader options and `load`, which reads a recording
with them. Its own module so that the subcommand modules import it, not `navinterp.cli` (which
imports them)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click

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


class PlainFloat(click.ParamType):
    """A float written as numbers are in files: no `_` digit separators (Python's float() takes
    "1_0" as 10, which no file format here does)."""

    name = "float"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        text = str(value)
        try:
            if "_" in text:
                raise ValueError
            return float(text)
        except ValueError:
            self.fail(f"{text!r} is not a number", param, ctx)


class PlainIntRange(click.IntRange):
    """click's IntRange without `_` digit separators ("1_0" is not 10)."""

    def convert(self, value, param, ctx):
        if isinstance(value, str) and "_" in value:
            self.fail(f"{value!r} is not an integer", param, ctx)
        return super().convert(value, param, ctx)


PLAIN_FLOAT = PlainFloat()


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
        click.option("--rate", type=PLAIN_FLOAT, default=None, callback=_finite_positive(MAX_RATE_HZ, "Hz"),
                     help="Sample rate in Hz, for logs without time stamps (board log)."),
        click.option("--duration", type=PLAIN_FLOAT, default=None, callback=_finite_positive(MAX_DURATION_S, "s"),
                     help="Recording duration in s, for logs without time stamps: dt = duration / samples."),
        click.option("--board", type=click.Path(dir_okay=False, path_type=Path), default=None,
                     help="Board description TOML (default: the thesis board)."),
        click.option("--unit", "units", multiple=True, callback=_unit_pairs,
                     help="Unit of a generic-CSV column or channel prefix the header lacks, NAME=UNIT "
                          "(e.g. acc=g, gyr=deg/s, t=ms); repeatable."),
        click.option("--axes", default=None, metavar="NAME",
                     help="Axes of the vector channels by name, one letter per file axis x, y, z: F/B, L/R, U/D "
                          "(or N/S, E/W), e.g. FRU (left-handed, tagtools), NED, FLU; converted to forward-left-up "
                          "(generic CSV; overrides a '# body_axes:' preamble line)."),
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
                 "sensor": "--sensor", "axes": "--axes", "on_bad_line": "--skip-bad-lines"}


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
