"""`navinterp calibrate KIND FILES… -o board.toml`: fit one sensor's calibration from recordings
and write it, with standard errors and sources, into a board description TOML."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from ..cli_options import PLAIN_FLOAT, load, reader_options
from ..errors import NavinterpError
from . import accelerometer, calfile, gyroscope, magnetometer, temperature

KINDS = ("temperature", "accelerometer", "gyro", "magnetometer")


def _values(rec, name: str, path: Path) -> tuple[np.ndarray, str]:
    """A channel's raw counts when the file has them (the board model works in counts), else SI."""
    if name not in rec:
        raise NavinterpError(f"{path}: no {name} channel (channels: {', '.join(sorted(rec.channels))})")
    ch = rec[name]
    if ch.raw is not None and ch.raw_unit == "count":
        return np.asarray(ch.raw, dtype=np.float64), "count"
    return ch.data, ch.unit


@click.command()
@click.argument("kind", type=click.Choice(KINDS))
@click.argument("files", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Board description TOML to write (the --board file, or the thesis board, extended).")
@click.option("--min-coverage", type=PLAIN_FLOAT, default=magnetometer.DEFAULT_MIN_COVERAGE, show_default=True,
              help="Magnetometer: fraction of the sphere of field directions the rotation must cover.")
@reader_options
def calibrate(kind, files, output, min_coverage, fmt, skip_bad_lines, **reader_opts):
    """Calibrate KIND from static recordings (temperature, accelerometer, gyro) or a free rotation
    (magnetometer); coefficients and standard errors go into OUTPUT. Counts when the file has them."""
    recs = [(p, load(p, fmt, skip_bad_lines, **reader_opts).recording) for p in files]
    doc = calfile.load_document(reader_opts.get("board"))
    sources = [str(p) for p in files]
    if kind == "magnetometer":
        parts = [_values(r, "magnetometer", p) for p, r in recs]
        m, unit = np.vstack([v for v, _ in parts]), parts[0][1]
        c = magnetometer.fit_ellipsoid(m, ", ".join(sources), min_coverage=min_coverage, unit=unit)
        cal = {"unit": unit, "model": "h = W (m - o), |h| = B", "hard_iron": c.hard_iron,
               "hard_iron_stderr": c.hard_iron_stderr, "soft_iron": c.soft_iron, "soft_iron_stderr": c.soft_iron_stderr,
               "field_strength": c.field_strength, "field_strength_stderr": c.field_strength_stderr,
               "residual_rms": c.residual_rms, "coverage": c.coverage, "n_samples": c.n_samples, "sources": sources}
        keys = {"zero_counts": calfile.axes_table(c.hard_iron)} if unit == "count" else {}
        click.echo(f"hard iron {np.round(c.hard_iron, 3)} ± {np.round(c.hard_iron_stderr, 3)} {unit}, field "
                   f"{c.field_strength:.3f} ± {c.field_strength_stderr:.3f} {unit}, residual {c.residual_rms:.3f}, "
                   f"coverage {c.coverage:.0%}")
    elif kind == "gyro":
        offs = []
        for p, r in recs:
            g, unit = _values(r, "gyroscope", p)
            offs.append(gyroscope.static_offset(g, str(p)))
        if len(offs) >= 2:
            o = gyroscope.offset_from_orientations(np.array([x.offset for x in offs]), sources)
        else:
            o = offs[0]
        longest_p, longest = max(recs, key=lambda pr: len(pr[1]))
        g, _ = _values(longest, "gyroscope", longest_p)
        noise = gyroscope.noise_parameters(gyroscope.allan_deviation(g, longest.rate_stats().rate_hz))
        cal = {"unit": unit, "offset": o.offset, "offset_stderr": o.stderr,
               "per_recording_offsets": [x.offset for x in offs], "white_noise_density": noise.white_noise_density,
               "white_noise_density_stderr": noise.white_noise_density_stderr,
               "bias_instability": noise.bias_instability, "bias_instability_stderr": noise.bias_instability_stderr,
               "allan_source": str(longest_p), "sources": sources}
        keys = {"zero_counts": calfile.axes_table(o.offset)} if unit == "count" else {}
        click.echo(f"offset {np.round(o.offset, 4)} ± {np.round(o.stderr, 4)} {unit}; white noise "
                   f"{np.round(noise.white_noise_density, 6)} {unit}/√Hz")
    elif kind == "accelerometer":
        segs = []
        for p, r in recs:
            a, unit = _values(r, "accelerometer", p)
            segs += accelerometer.static_segments(a, r.rate_stats().rate_hz, source=str(p))
        k = accelerometer.calibrate(segs)
        cal = {"unit": unit, "model": "f = K (a - b), K lower triangular, m/s^2", "offset": k.offset,
               "offset_stderr": k.offset_stderr, "matrix": k.matrix, "matrix_stderr": k.matrix_stderr,
               "gravity": k.gravity, "residual_rms": k.residual_rms, "n_orientations": k.n_orientations,
               "sources": sources}
        keys = {"zero_counts": calfile.axes_table(k.offset)} if unit == "count" else {}
        click.echo(f"offset {np.round(k.offset, 4)} ± {np.round(k.offset_stderr, 4)} {unit}, scale "
                   f"{np.round(k.scale, 6)}, {k.n_orientations} orientations, residual {k.residual_rms:.4f} m/s^2")
    else:
        T = np.concatenate([_values(r, "temperature", p)[0] for p, r in recs])
        t_cal = doc.get("temperature", {}).get("calibration_counts")
        for sensor in ("accelerometer", "gyroscope"):
            vals = [_values(r, sensor, p) for p, r in recs if sensor in r]
            if len(vals) != len(recs):
                continue
            v = np.vstack([x for x, _ in vals])
            tk = temperature.fit_temperature_coefficient(T, v, t_cal=t_cal, common=True, source=", ".join(sources))
            per = temperature.fit_temperature_coefficient(T, v, t_cal=t_cal, source=", ".join(sources))
            calfile.update(doc, sensor, {
                "temperature_coefficient": tk.coefficient[0],
                "temperature_coefficient_stderr": tk.coefficient_stderr[0],
                "per_axis_coefficient": per.coefficient, "per_axis_coefficient_stderr": per.coefficient_stderr,
                "t_cal": tk.t_cal, "temperature_range": tk.temperature_range, "n_samples": tk.n_samples,
                "sources": sources}, {"temperature_coefficient": tk.coefficient[0]})
            click.echo(f"{sensor}: temperature coefficient {tk.coefficient[0]:.6g} ± {tk.coefficient_stderr[0]:.2g} "
                       f"per count at T_cal {tk.t_cal:.4f}")
        calfile.write(doc, output)
        click.echo(f"wrote {output}")
        return
    calfile.update(doc, "gyroscope" if kind == "gyro" else kind, cal, keys)
    calfile.write(doc, output)
    click.echo(f"wrote {output}")
