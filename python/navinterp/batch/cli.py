"""`navinterp batch MANIFEST -o DIR`: `navinterp run` on many recordings, in parallel."""

from __future__ import annotations

import glob
from pathlib import Path

import click

from ..cli_options import PlainIntRange

HELP_SHORT = ("Run many recordings (a CSV or TOML manifest, or a glob) in parallel, locally or on a Dask cluster: "
              "each one's outputs as `run` writes them in DIR/NAME, then DIR/summary.csv and DIR/index.html.")


@click.command("batch", help=HELP_SHORT + """

MANIFEST: a CSV file with a header naming the columns recording (required), fixes, method, options
and name; or a TOML file of [[recordings]] tables with the same keys; or a glob of recordings
(quoted, e.g. 'walks/*/imu.csv') with --fixes giving each one's fixes file. Relative paths are
relative to the manifest. options: further `navinterp run` options, as on its command line
(e.g. "--rate 74.45 --fix-sigma 0.1"). Every row is checked before any work: a mistake is an
error naming the manifest, line and field.

DIR/NAME: the name field, else the recording's file stem, with the folders above it put in front
where stems collide (walk1-imu, walk2-imu), and -2, -3 for the same file listed twice.

A recording whose complete output set (manifest.json, every file matching its SHA-256, the same
input files) is already there is skipped (--force redoes it). A recording that fails is listed in
the summary with the one-line error `run` would print; the others go on.

Exit status: 0 when every recording has its outputs (run or skipped), 1 when any failed, 2 for an
error in the manifest or the options (nothing run).""")
@click.argument("manifest")
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Output folder: DIR/NAME/ per recording (path.csv, residuals.csv, calibration, report.html, "
                   "manifest.json), DIR/summary.csv and DIR/index.html.")
@click.option("-j", "--jobs", type=PlainIntRange(min=1), default=None,
              help="Local worker processes (default: one per core).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on the Dask distributed scheduler at ADDRESS (e.g. tcp://host:8786) instead; needs the "
                   "extra dask (pip install 'navinterp[dask]'), and the workers must see the recordings and DIR "
                   "at the same paths.")
@click.option("--force", is_flag=True, help="Redo recordings whose complete output set is already there.")
@click.option("--no-report", "no_report", is_flag=True, help="Write no report.html (index.html then links none).")
@click.option("--fixes", "fixes_pattern", default=None, metavar="PATTERN",
              help="With a glob: each recording's fixes file, {dir} (its folder), {stem} and {name} (its file "
                   "name) replaced, e.g. '{dir}/fixes.csv'.")
@click.option("--method", default=None, help="Method for rows that name none (default auto).")
@click.option("--options", "options", default=None, metavar="'RUN OPTIONS'",
              help="`navinterp run` options for rows that give none, e.g. '--fix-sigma 0.1'.")
def batch_command(manifest, output, jobs, scheduler, force, no_report, fixes_pattern, method, options):
    from ..errors import NavinterpError
    from .manifest import glob_rows, option_words, read_manifest
    from .runner import connect, run_batch

    if jobs is not None and scheduler is not None:
        raise click.UsageError("-j sets local processes and --scheduler a Dask cluster: give one of them")
    words = option_words(options, "--options") if options else ()
    path = Path(manifest)
    if path.is_file():
        if fixes_pattern is not None:
            raise click.UsageError(f"{manifest} is a manifest: its rows give their fixes (--fixes is for a glob)")
        rows = read_manifest(path, method=method, options=words)
    elif glob.has_magic(manifest):
        rows = glob_rows(manifest, fixes_pattern, method or "auto", words)
    else:
        raise NavinterpError(f"{manifest}: no such manifest file (and not a glob pattern)")
    client = connect(scheduler) if scheduler is not None else None
    try:
        results = run_batch(rows, output, n_jobs=jobs, client=client, report=not no_report, force=force)
    finally:
        if client is not None:
            client.close()
    failed = [r for r in results if r["status"] == "failed"]
    skipped = sum(r["status"] == "skipped" for r in results)
    for r in failed:
        click.echo(f"{r['name']}: {r['error']}", err=True)
    click.echo(f"{len(results)} recordings: {len(results) - len(failed) - skipped} run, {skipped} skipped (complete "
               f"already), {len(failed)} failed")
    click.echo(f"wrote {output / 'summary.csv'} and {output / 'index.html'}")
    if failed:
        click.get_current_context().exit(1)
