"""`navinterp orient RECORDING -o attitude.csv [--offline]`: the attitude of a recording per
sample — quaternion, Euler angles, gyro offset and magnetometer weight — as a CSV whose `#`
header names the units and frames."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from ..cli_options import PLAIN_FLOAT, load, reader_options

COLUMNS = ("t_s", "qw", "qx", "qy", "qz", "roll_deg", "pitch_deg", "yaw_deg", "bias_x_rad_s", "bias_y_rad_s",
           "bias_z_rad_s", "mag_weight")


def attitude_table(est) -> np.ndarray:
    """The CSV's columns (N × 12) from an `AttitudeEstimate`."""
    from .tilt import to_rotation

    zyx = np.degrees(to_rotation(est.q).as_euler("ZYX"))
    mw = est.mag_weight if est.mag_weight is not None else np.zeros(len(est.t))
    return np.column_stack([est.t, est.q, zyx[:, 2], zyx[:, 1], zyx[:, 0], est.bias, mw])


def header(source: Path, offline: bool, notes: list[str]) -> str:
    mode = ("offline: forward-backward smoother over the whole recording (orient(smooth=True))" if offline
            else "real time: causal filter, each sample from the samples up to it (orient())")
    lines = [f"navinterp orient {source}", f"estimator: {mode}",
             "frames: body = the sensor axes; navigation = ENU (x east, y north, z up)",
             "q = qw qx qy qz: unit quaternion (Hamilton, scalar first), body -> ENU (v_enu = q v_body q*)",
             "roll_deg pitch_deg yaw_deg: R = Rz(yaw) Ry(pitch) Rx(roll), degrees; yaw counter-clockwise "
             "from east about up (90 = body x north)",
             "bias_*_rad_s: estimated gyro offset, rad/s, body axes (true rate = measured - bias)",
             "mag_weight: weight of the magnetometer in the heading at that sample (0 = not used: "
             "disturbed, missing or no magnetometer; 1 = used)",
             *(f"note: {n}" for n in notes),
             ",".join(COLUMNS)]
    return "\n".join(lines)


@click.command()
@click.argument("recording", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="CSV to write (one row per sample).")
@click.option("--offline", is_flag=True,
              help="Smooth over the whole recording (forward-backward) instead of the real-time filter.")
@click.option("--no-magnetometer", is_flag=True, help="Ignore the magnetometer (heading relative to the start).")
@click.option("--declination", type=PLAIN_FLOAT, default=0.0, show_default=True,
              help="Magnetic declination, degrees east of true north (0: yaw relative to magnetic north).")
@reader_options
def orient_command(recording, output, offline, no_magnetometer, declination, fmt, skip_bad_lines, **reader_opts):
    """Write the attitude of RECORDING (body -> ENU) per sample to OUTPUT: quaternion, Euler angles,
    gyro offset and magnetometer weight, units and frames in the header."""
    from . import FilterOptions, orient
    from .realtime import RealtimeOptions

    if not np.isfinite(declination) or abs(declination) > 180:
        raise click.BadParameter(f"{declination!r}: a declination is a finite angle within ±180°",
                                 param_hint="--declination")
    rec = load(recording, fmt, skip_bad_lines, **reader_opts).recording
    use_mag = False if no_magnetometer else None
    if offline:
        est = orient(rec, smooth=True, use_magnetometer=use_mag, options=FilterOptions(declination_deg=declination))
    else:
        est = orient(rec, use_magnetometer=use_mag, realtime_options=RealtimeOptions(declination_deg=declination))
    table = attitude_table(est)
    fmt_cols = ["%.6f", *["%.9f"] * 4, *["%.4f"] * 3, *["%.7g"] * 3, "%.3g"]
    np.savetxt(output, table, delimiter=",", fmt=fmt_cols, header=header(recording, offline, est.notes),
               comments="# ")
    click.echo(f"{len(table)} samples -> {output}")
    for n in est.notes:
        click.echo(f"  {n}")
