"""`navinterp simulate PRESET -o DIR`: write a simulated recording, its fixes, truth and parameters."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument("preset", required=False)
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output directory (created).")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed: same seed, identical files.")
@click.option("--duration", type=float, default=None, help="Duration in s (default: the preset's own).")
@click.option("--imu", "board", type=click.Choice(["thesis", "mems"]), default=None,
              help="Sensor board: the thesis board (board.log, ~74 Hz) or a modern MEMS IMU (imu.csv).")
@click.option("--list", "list_", is_flag=True, help="List the presets and exit.")
def simulate(preset, output, seed, duration, board, list_):
    """Simulate PRESET: writes board.log (thesis board) or imu.csv (MEMS), fixes.csv (t s, x y z m ENU,
    sigma m) with fixes_truth.csv, truth.csv (position m, velocity m/s, quaternion body->ENU, body rate
    rad/s, specific force m/s^2) and params.json (every error parameter)."""
    from .presets import PRESETS, run, scenario, write

    if list_:
        for p in PRESETS.values():
            click.echo(f"{p.name:18s} {p.description}")
        return
    if preset is None or output is None:
        raise click.UsageError("give a PRESET and -o DIR (or --list)")
    if preset not in PRESETS:
        raise click.UsageError(f"no preset {preset!r}; `navinterp simulate --list` lists them")
    if duration is not None and duration <= 0:
        raise click.UsageError("--duration must be a positive number of seconds")
    sc = scenario(preset, duration, board)
    res = run(sc, seed)
    for p in write(res, output):
        click.echo(f"wrote {p}")
    if sc.board == "thesis":
        click.echo(f"read back with: navinterp info {output / 'board.log'} --rate {sc.rate_hz!r}")
