"""`navinterp simulate PRESET -o DIR`: write a simulated recording, its fixes, truth and parameters."""

from __future__ import annotations

from pathlib import Path

import click

from ..cli_options import MAX_DURATION_S, PLAIN_FLOAT, PlainIntRange, _finite_positive


@click.command()
@click.argument("preset", required=False)
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output directory (created).")
@click.option("--seed", type=PlainIntRange(min=0, max=2**63 - 1), default=0, show_default=True,
              help="Random seed (0 or more): same seed, identical files.")
@click.option("--duration", type=PLAIN_FLOAT, default=None, callback=_finite_positive(MAX_DURATION_S, "s"),
              help="Duration in s (default: the preset's own).")
@click.option("--imu", "board", type=click.Choice(["thesis", "mems"]), default=None,
              help="Sensor board: the thesis board (board.log, ~74 Hz) or a modern MEMS IMU (imu.csv).")
@click.option("--list", "list_", is_flag=True, help="List the presets and exit.")
@click.option("--overwrite", is_flag=True, help="Write into a folder that holds files other than a previous "
              "navinterp output set.")
def simulate(preset, output, seed, duration, board, list_, overwrite):
    """Simulate PRESET: writes board.log (thesis board) or imu.csv (MEMS), fixes.csv (t s, x y z m ENU,
    sigma m) with fixes_truth.csv, truth.csv (position m, velocity m/s, quaternion body->ENU, body rate
    rad/s, specific force m/s^2) and params.json (every error parameter)."""
    from ..export.manifest import OutputSet
    from .presets import ANIMAL_PRESETS, PRESETS, SIMULATED_FILES, run, scenario, write

    if list_:
        for known in PRESETS.values():
            click.echo(f"{known.name:18s} {known.description}")
        for name, fn in ANIMAL_PRESETS.items():
            click.echo(f"{name:18s} {(fn.__doc__ or '').strip().splitlines()[0].rstrip('.')}")
        return
    if preset is None or output is None:
        raise click.UsageError("give a PRESET and -o DIR (or --list)")
    if preset in ANIMAL_PRESETS:
        if board is not None:
            raise click.UsageError(f"--imu does not apply to {preset} (its tag is its own)")
        _animal(preset, output, seed, duration, overwrite)
        return
    if preset not in PRESETS:
        raise click.UsageError(f"no preset {preset!r}; `navinterp simulate --list` lists them")
    out = OutputSet(output, command="simulate", names=SIMULATED_FILES, overwrite=overwrite)
    try:
        sc = scenario(preset, duration, board)
    except ValueError as e:
        if duration is None:
            raise
        raise click.BadParameter(f"{duration!r} s is too short for preset {preset} ({e})",
                                 param_hint="--duration") from None
    res = run(sc, seed)
    with out:
        written = write(res, output, file=out.file)
    for p in written:
        click.echo(f"wrote {p}")
    click.echo(f"wrote {output / 'manifest.json'}")
    if sc.board == "thesis":
        click.echo(f"read back with: navinterp info {output / 'board.log'} --rate {sc.rate_hz!r}")


def _animal(preset: str, output: Path, seed: int, duration: float | None, overwrite: bool) -> None:
    """An animal preset: imu.csv (generic CSV: accelerometer m/s^2, magnetometer uT, depth m),
    fixes.csv (the surface GPS fixes), truth.csv (t s, x y z m ENU)."""
    from ..export import write_recording
    from ..export.manifest import OutputSet
    from .fixes import write_fixes_csv, write_positions_csv
    from .presets import ANIMAL_PRESETS, SIMULATED_FILES

    out = OutputSet(output, command="simulate", names=SIMULATED_FILES, overwrite=overwrite)
    sim = ANIMAL_PRESETS[preset](seed, **({} if duration is None else {"duration_s": duration}))
    with out:
        written = [out.file("imu.csv"), out.file("fixes.csv"), out.file("truth.csv")]
        write_recording(sim.recording, written[0])
        write_fixes_csv(written[1], sim.fixes)
        write_positions_csv(written[2], sim.recording.t, sim.truth_p)
    for p in written:
        click.echo(f"wrote {p}")
    click.echo(f"wrote {output / 'manifest.json'}")
    click.echo(f"run with: navinterp run {written[0]} --fixes {written[1]} --declination {sim.declination_deg:g} "
               f"--method fit-tracks --speed-channel depth-rate -o DIR")
