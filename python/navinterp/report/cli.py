"""`navinterp report DIR`: the HTML report (and optionally PNG figures) of the files write_solution wrote."""

from __future__ import annotations

from pathlib import Path

import click


def _read_reference(path: Path):
    """A reference trajectory from a CSV with t[s],x[m],y[m],z[m] (further columns, e.g. qw..qz, ignored)."""
    from ..errors import NavinterpError
    from ..export.path import _read_table
    from ..model import Reference

    cols, _ = _read_table(path)
    need = ["t[s]", "x[m]", "y[m]", "z[m]"]
    missing = [c for c in need if c not in cols]
    if missing:
        raise NavinterpError(f"{path}: a reference needs the columns {', '.join(need)}; missing {', '.join(missing)}")
    import numpy as np

    return Reference(cols["t[s]"], np.column_stack([cols[c] for c in need[1:]]))


@click.command()
@click.argument("directory", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="The HTML file (default: DIRECTORY/report.html).")
@click.option("--reference", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="Reference trajectory or withheld points, CSV with t[s],x[m],y[m],z[m] in the path's frame "
                   "(e.g. the simulator's truth.csv).")
@click.option("--figures", is_flag=True, help="Also write PNG figures (plan.png, error.png) into DIRECTORY.")
@click.option("--title", default=None, help="Title of the report.")
def report(directory, output, reference, figures, title):
    """Write one self-contained HTML report (works offline) of a solution DIRECTORY holding path.csv,
    residuals.csv and calibration.json (as navinterp's write_solution writes them)."""
    from ..errors import NavinterpError
    from ..export import read_solution
    from ..export.manifest import MANIFEST, add_to_set, drop_from_set
    from ..export.results import SOLUTION_FILES
    from .html import write_report

    sol = read_solution(directory)  # refuses an incomplete or inconsistent set
    ref = _read_reference(reference) if reference is not None else None
    out_path = output or directory / "report.html"
    # a report (and figures) written into the set's folder joins the set: out of the manifest while
    # it is rewritten, back in with its new hash after
    in_set = out_path.resolve().parent == directory.resolve()
    if in_set and out_path.name in (set(SOLUTION_FILES) - {"report.html"}) | {MANIFEST}:
        raise NavinterpError(f"{out_path}: is a file of the output set; give the report another name")
    figure_names = ["plan.png", "error.png"] if figures else []
    drop_from_set(directory, ([out_path.name] if in_set else []) + figure_names)
    out = write_report(sol, out_path, reference=ref, title=title)
    click.echo(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    written = [out] if in_set else []
    if figures:
        from .figures import write_figures

        for p in write_figures(sol, directory, reference=ref):
            click.echo(f"wrote {p}")
            written.append(p)
    if written:
        add_to_set(directory, written)
