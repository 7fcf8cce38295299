"""`navinterp run`: the main job: read a recording and its fixes, reconstruct the path, write it."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ..cli_options import PLAIN_FLOAT, check_sigma, load, parse_origin_option, reader_options
from .methods import METHODS

# the methods' own defaults of fix_sigma_m (a test checks this against their options)
FIX_SIGMA_HELP = ("Standard deviation (m) of fixes that state none. Default per method: 0.05 m for parallel-double, "
                  "free-double and free-strapdown; 0.5 m for parallel-heading, free-heading, straight-line, "
                  "fit-tracks, gundog and pdr; 0.05 m for smoother (under auto each candidate its own).")


def _positive(value, name, unit, limit):
    if value is not None and not (math.isfinite(value) and 0 < value <= limit):
        raise click.BadParameter(f"{value!r} {unit}: must be a finite number > 0 and at most {limit:g} {unit}",
                                 param_hint=name)
    return value


def _in_range(value, name, limit):
    if value is not None and not (math.isfinite(value) and -limit <= value <= limit):
        raise click.BadParameter(f"{value!r}: must be a finite number of degrees in -{limit:g} .. {limit:g}",
                                 param_hint=name)
    return value


@click.command("run")
@click.argument("recording", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--fixes", "fixes_path", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="Fixes file: generic fixes CSV (t[s],x[m],y[m],z[m][,sigma[m]] or lat/lon/h) or an RTKLIB .pos. "
                   "Default: the fixes the recording's own format holds (waypoints, GPS).")
@click.option("--method", type=click.Choice(["auto", *sorted(METHODS)]), default="auto", show_default=True,
              help="Interpolation method; auto picks the best the data supports and says why.")
@click.option("--fix-sigma", type=PLAIN_FLOAT, default=None, callback=lambda c, p, v: check_sigma(v, "--fix-sigma"),
              help=FIX_SIGMA_HELP)
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Output folder: path.csv (t[s],x[m],y[m],z[m], velocity m/s, sigma m), residuals, calibration.")
@click.option("--report", "make_report", is_flag=True, help="Also write report.html (self-contained, offline).")
@click.option("--overwrite", is_flag=True, help="Write into an output folder that holds files other than a "
              "previous navinterp output set (those of the same names are replaced).")
@click.option("--origin", default=None, metavar="LAT,LON[,H]",
              help="Geodetic origin (degrees, m) of local ENU fixes, for path.geojson and path.gpx; fixes "
                   "given as latitude/longitude carry their own.")
@click.option("--speed", "speed_m_s", type=PLAIN_FLOAT, default=None, metavar="M_S",
              callback=lambda c, p, v: _positive(v, "--speed", "m/s", 1e3),
              help="Constant speed (m/s) along the body's travel axis, for the dead-reckoning methods without a "
                   "speed channel (fit-tracks, gundog); the prior mean of parallel-heading's and free-heading's "
                   "speed (± half of it); the smoother's speed along the forward axis between the start and end rests "
                   "(± a quarter of it). Under auto: the candidates that take it.")
@click.option("--declination", "declination_deg", type=PLAIN_FLOAT, default=None, metavar="DEG",
              callback=lambda c, p, v: _in_range(v, "--declination", 180.0),
              help="Magnetic declination (degrees east of true north) added to every heading computed from the "
                   "magnetometer (fit-tracks, gundog, pdr, parallel-heading, free-heading, free-strapdown, smoother).")
@click.option("--speed-channel", "speed_channel", default=None, metavar="NAME",
              help="Channel (m/s) of a measured speed for fit-tracks and gundog (default: 'speed' when the recording "
                   "has it; its NaN spans interpolated up to 5 s, longer ones bridged, with a note), or 'depth-rate': "
                   "the speed from the depth rate over sin(pitch) where the animal dives steeply (|pitch| >= 20 deg, "
                   ">= 1 m deep), level spans scaled from the fixes: one scale per run of segments with no measured "
                   "speed (a diver's surface interval) by least squares with the fixes' sigma, else per segment to its "
                   "chord. parallel-heading and free-heading "
                   "use it with --heading-speed channel.")
@click.option("--heading-speed", "heading_speed", type=click.Choice(["constant", "channel", "segments",
                                                                     "accelerometer"]), default=None,
              help="Speed model of parallel-heading and free-heading: one constant (default), a channel x a scale, "
                   "one speed per segment between fixes (prior: the constant fit's, or --speed, +- 50 %), or the "
                   "integrated accelerometer.")
@click.option("--time-offset-state", "time_offset_state", type=click.Choice(["auto", "on", "off"]), default=None,
              help="smoother: carry the IMU-to-fix clock offset as an error state of the final pass (s; prior "
                   "0.1 s about the searched or given offset), refining it and giving its sigma: the estimate and "
                   "sigma in the solution's notes and metadata (time_offset_s, time_offset_sigma_s). auto: where "
                   "the fixes are dense (>= 20 at >= 1 Hz). Default: off.")
@click.option("--cross-validate", "cross_validate", is_flag=True,
              help="Test the named method's σ at withheld fixes, as auto does for its choice: a refit per interior "
                   "fix (up to 10), and σ scaled with a warning where the withheld errors exceed it (χ² test).")
@reader_options
def run_command(recording, fixes_path, method, fix_sigma, output, make_report, overwrite, origin, speed_m_s,
                declination_deg, speed_channel, heading_speed, fmt, cross_validate=False, time_offset_state=None,
                **reader_opts):
    """Reconstruct the path between the fixes with the sensor calibration solved from them, and
    carry it past the last fix. Positions in m in the fixes' frame (ENU unless they say otherwise)."""
    sol, written = solve_and_write(recording, fixes_path, method, fix_sigma, output, make_report, overwrite, origin,
                                   speed_m_s, declination_deg, speed_channel, heading_speed, fmt,
                                   cross_validate=cross_validate, time_offset_state=time_offset_state,
                                   **reader_opts)
    click.echo(sol.summary())
    for p in written:
        click.echo(f"wrote {p}")
    click.echo(f"wrote {output / 'manifest.json'} (the set's files with their SHA-256)")


def solve_and_write(recording, fixes_path, method, fix_sigma, output, make_report, overwrite, origin, speed_m_s,
                    declination_deg, speed_channel, heading_speed, fmt, cross_validate=False, time_offset_state=None,
                    **reader_opts):
    """What `navinterp run` does with its (parsed) options, without printing: read, fit, write the
    output set (atomically, manifest last). Returns the Solution and the paths written. One place
    for it: `navinterp batch` calls it per recording, so its outputs are `run`'s."""
    from .. import read_fixes
    from ..estimate.methods import interpolate
    from ..export import write_solution_files
    from ..export.manifest import OutputSet
    from ..export.results import SOLUTION_FILES

    origin = parse_origin_option(origin)
    inputs = [("recording", recording)] + ([("fixes", fixes_path)] if fixes_path is not None else [])
    out = OutputSet(output, command="run", inputs=inputs, names=SOLUTION_FILES, overwrite=overwrite)

    ds = load(recording, fmt, **reader_opts)
    if fixes_path is not None:
        fixes = read_fixes(fixes_path, recording=ds.recording)
    elif ds.fixes is not None:
        fixes = ds.fixes
    else:
        raise click.UsageError(f"{recording} holds no fixes: give them with --fixes FILE")
    given = {"fix_sigma_m": fix_sigma, "speed_m_s": speed_m_s, "declination_deg": declination_deg,
             "speed_channel": speed_channel, "speed": heading_speed}
    options = {k: v for k, v in given.items() if v is not None}
    if time_offset_state is not None:
        options["time_offset_state"] = {"on": True, "off": False}.get(time_offset_state, time_offset_state)
    # everything between reading and writing is the API's: what `run` does, a Python caller gets
    sol = interpolate(ds.recording, fixes, method, cross_validate=cross_validate, **options)
    with out:
        written = write_solution_files(sol, out, origin=origin)
        if make_report:
            from ..report import write_report

            written.append(write_report(sol, out.file("report.html"), recording=ds.recording,
                                        reference=ds.reference))
    return sol, written
