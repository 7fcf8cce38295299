"""What a batch is given: rows of (recording, fixes, method, options), read from a CSV or TOML
manifest or made from a glob, each checked by `navinterp run`'s own option parser before any work
is done, so that a mistake is an error naming the manifest, its line and the field.

CSV: a header naming the columns `recording` (required), `fixes`, `method`, `options`, `name`;
lines starting with `#` and blank lines are skipped. TOML: `[[recordings]]` tables with the same
keys (`options` a string, a list of strings or a table). Relative paths are relative to the
manifest's folder. `options` are further `navinterp run` options as on its command line
(`--rate 74.45 --fix-sigma 0.1`); a TOML table `{rate = 74.45, skip-bad-lines = true}` says the same.

Names (the output folder of each recording, `DIR/<name>/`): the `name` field if given, else the
recording's file stem; where stems collide, the folders above are put in front (`walk1-imu`) until
the names differ; rows still alike (the same file listed twice) get `-2`, `-3` in manifest order.
Characters other than letters, digits, `.`, `_` and `-` become `_`.
"""

from __future__ import annotations

import csv
import glob as globlib
import io
import re
import shlex
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import FormatError, NavinterpError

COLUMNS = ("recording", "fixes", "method", "options", "name")
# the options batch sets itself (per row: columns; per batch: -o DIR, --report)
RESERVED_OPTIONS = {"-o": "the output folder is DIR/<name>", "--output": "the output folder is DIR/<name>",
                    "--fixes": "fixes is a column (field) of its own", "--method": "method is a column of its own",
                    "--report": "batch writes every report (navinterp batch --no-report: none)",
                    "--overwrite": "batch writes only into its own folders", "--help": "not a run option here",
                    "-h": "not a run option here"}
# file names batch writes in DIR beside the recordings' folders
RESERVED_NAMES = ("summary.csv", "index.html")


@dataclass(frozen=True)
class Row:
    """One recording of a batch. `options`: further `navinterp run` options as command-line words;
    `source`: where the row was given (manifest and line), for messages."""

    recording: Path
    fixes: Path | None = None
    method: str = "auto"
    options: tuple[str, ...] = ()
    name: str | None = None
    source: str = ""
    line: int | None = None
    params: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)


def option_words(value: Any, where: str) -> tuple[str, ...]:
    """`options` as command-line words: a string (split as a shell would), a list of strings, or a
    mapping {option: value} (True: a flag; a list: the option repeated)."""
    if value is None or value == "":
        return ()
    if isinstance(value, str):
        try:
            return tuple(shlex.split(value))
        except ValueError as e:
            raise NavinterpError(f"{where}: {e} in {value!r}") from None
    if isinstance(value, Mapping):
        words: list[str] = []
        for key, v in value.items():
            flag = "--" + str(key).lstrip("-").replace("_", "-")
            for item in (v if isinstance(v, list) else [v]):
                if item is True:
                    words.append(flag)
                elif item is False:
                    continue
                elif isinstance(item, (str, int, float)):
                    words += [flag, str(item)]
                else:
                    raise NavinterpError(f"{where}: option {key!r} = {item!r} is not a string, number or true/false")
        return tuple(words)
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise NavinterpError(f"{where}: options must be a string, a list of strings or a table, not {value!r}")


def _field_of(param_name: str | None) -> str:
    return {"recording": "recording", "fixes_path": "fixes", "method": "method"}.get(param_name or "", "options")


def check_row(row: Row) -> Row:
    """`row` with its `navinterp run` parameters parsed by run's own parser (files exist, the
    method is known, every option is run's and valid); a FormatError naming the field otherwise."""
    import click

    from ..estimate.cli import run_command

    src = row.source or str(row.recording)

    def fail(fld: str, reason: str):
        return FormatError(src, " ".join(reason.split()), line=row.line, field=fld)

    for w in row.options:
        key = w.split("=", 1)[0]
        if not key.startswith("--") and key[:2] in ("-o", "-h"):  # a short option with its value glued on
            key = key[:2]
        if key in RESERVED_OPTIONS:
            raise fail("options", f"{key}: {RESERVED_OPTIONS[key]}")
    args = [str(row.recording), "--method", row.method, "-o", "."]
    if row.fixes is not None:
        args += ["--fixes", str(row.fixes)]
    args += list(row.options)
    try:
        ctx = run_command.make_context("run", args)
    except click.BadParameter as e:
        raise fail(_field_of(e.param.name if e.param is not None else None), e.format_message()) from None
    except click.ClickException as e:
        raise fail("options", e.format_message()) from None
    params = dict(ctx.params)
    params.pop("output")
    params.pop("make_report")
    return Row(row.recording, row.fixes, row.method, row.options, row.name, row.source, row.line, params)


_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")


def _safe(name: str) -> str:
    return _UNSAFE.sub("_", name).strip(".") or "_"


def assign_names(rows: Sequence[Row]) -> list[str]:
    """Each row's folder name under DIR (the rule in the module text); case-insensitively unique."""
    given: dict[str, Row] = {}
    for r in rows:
        if r.name is None:
            continue
        n = _safe(r.name)
        if n.lower() in given:
            first = given[n.lower()]
            raise FormatError(r.source or str(r.recording), f"name {r.name!r} is also the name of "
                              f"{first.source or first.recording}", line=r.line, field="name")
        given[n.lower()] = r
    names: list[str | None] = [None if r.name is None else _safe(r.name) for r in rows]
    depth = {i: 0 for i, r in enumerate(rows) if r.name is None}

    def candidate(i: int) -> str:
        p = Path(rows[i].recording).resolve()
        parts = [p.stem, *[q.name for q in p.parents][:depth[i]]]
        return _safe("-".join(reversed(parts)))

    while True:
        proposal = {i: candidate(i) for i in depth}
        taken: dict[str, list[int]] = {}
        for i, n in proposal.items():
            taken.setdefault(n.lower(), []).append(i)
        # a longer name helps only where the files differ (the same file listed twice gets -2)
        clash = [i for group in taken.values()
                 if len({Path(rows[j].recording).resolve() for j in group}) > 1 for i in group]
        clash += [i for i, n in proposal.items() if n.lower() in given]
        grow = [i for i in set(clash) if depth[i] < len(Path(rows[i].recording).resolve().parents)]
        if not grow:
            break
        for i in grow:
            depth[i] += 1
    seen = {n.lower() for n in given}
    for i in sorted(depth):
        base = proposal[i]
        n, k = base, 1
        while n.lower() in seen or n.lower() in RESERVED_NAMES:
            k += 1
            n = f"{base}-{k}"
        seen.add(n.lower())
        names[i] = n
    out = [n for n in names if n is not None]
    for r, n in zip(rows, out, strict=True):
        if n.lower() in RESERVED_NAMES:
            raise FormatError(r.source or str(r.recording), f"name {n!r} is a file batch writes in DIR",
                              line=r.line, field="name")
    return out


def _resolve(base: Path, text: str) -> Path:
    p = Path(text).expanduser()
    return p if p.is_absolute() else base / p


def read_manifest(path: str | Path, method: str | None = None, options: Sequence[str] = ()) -> list[Row]:
    """The checked rows of a CSV or TOML manifest (by its suffix: .toml is TOML, anything else
    CSV). `method` and `options`: defaults for rows that leave those fields empty."""
    from ..readers.text import read_text

    path = Path(path)
    text = read_text(path, "manifest")
    raw = _toml_rows(path, text) if path.suffix.lower() == ".toml" else _csv_rows(path, text)
    if not raw:
        raise FormatError(path, "no recordings listed")
    rows = []
    for line, d, key_lines in raw:
        where = f"{path}, line {line}"
        rec = d.get("recording")
        if not isinstance(rec, str) or not rec.strip():
            raise FormatError(path, "empty: every row names its recording file", line=line, field="recording")
        for key in ("fixes", "method", "name"):
            if d.get(key) is not None and not isinstance(d[key], str):
                raise FormatError(path, f"{d[key]!r} is not a string", line=line, field=key)
        fixes = d.get("fixes") or None
        try:
            words = option_words(d.get("options"), where + ", field options")
        except NavinterpError as e:
            raise FormatError(path, str(e).split(": ", 1)[1], line=line, field="options") from None
        row = Row(recording=_resolve(path.parent, rec.strip()),
                  fixes=_resolve(path.parent, fixes.strip()) if fixes else None,
                  method=(d.get("method") or "").strip() or method or "auto",
                  options=words if d.get("options") not in (None, "") else tuple(options),
                  name=(d.get("name") or "").strip() or None, source=str(path), line=line)
        try:
            rows.append(check_row(row))
        except FormatError as e:  # a TOML field's own line, where it has one
            if e.field in key_lines:
                raise FormatError(path, e.reason, line=key_lines[e.field], field=e.field) from None
            raise
    return rows


def _csv_rows(path: Path, text: str) -> list[tuple[int, dict[str, Any], dict[str, int]]]:
    lines = [(i + 1, s) for i, s in enumerate(text.splitlines()) if s.strip() and not s.lstrip().startswith("#")]
    if not lines:
        raise FormatError(path, "empty manifest: a header line (recording,fixes,method,options,name) and a row "
                          "per recording")
    header_line, header_text = lines[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    for h in header:
        if h not in COLUMNS:
            raise FormatError(path, f"unknown column {h!r}; the columns are {', '.join(COLUMNS)}",
                              line=header_line, field=h)
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise FormatError(path, f"column {dup!r} given twice", line=header_line, field=dup)
    if "recording" not in header:
        raise FormatError(path, "no recording column in the header", line=header_line)
    out: list[tuple[int, dict[str, Any], dict[str, int]]] = []
    for line, s in lines[1:]:
        values = next(csv.reader(io.StringIO(s)))
        if len(values) > len(header):
            raise FormatError(path, f"{len(values)} fields for the header's {len(header)} columns", line=line,
                              field=str(len(header) + 1))
        out.append((line, {h: v for h, v in zip(header, values, strict=False)}, {}))
    return out


def _toml_rows(path: Path, text: str) -> list[tuple[int, dict[str, Any], dict[str, int]]]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise FormatError(path, f"not TOML: {e}") from None
    extra = sorted(k for k in doc if k != "recordings")
    if extra:
        raise FormatError(path, f"unknown key {extra[0]!r}; a manifest holds [[recordings]] tables", field=extra[0])
    tables = doc.get("recordings")
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise FormatError(path, "no [[recordings]] tables", field="recordings")
    # tomllib keeps no positions: each table's line is its [[recordings]] header's, each key's the
    # first line in the table that starts with it
    lines = text.splitlines()
    heads = [i + 1 for i, s in enumerate(lines) if re.match(r"\s*\[\[\s*recordings\s*\]\]", s)]
    out = []
    for k, t in enumerate(tables):
        line = heads[k] if len(heads) == len(tables) else None
        key_lines: dict[str, int] = {}
        if line is not None:
            end = heads[k + 1] - 1 if k + 1 < len(heads) else len(lines)
            for n in range(line, end):
                m = re.match(r"\s*\"?([A-Za-z0-9_-]+)\"?\s*=", lines[n])
                if m:
                    key_lines.setdefault(m.group(1), n + 1)
        for key in t:
            if key not in COLUMNS:
                raise FormatError(path, f"unknown key {key!r} in [[recordings]] table {k + 1}; the keys are "
                                  f"{', '.join(COLUMNS)}", line=key_lines.get(key, line), field=key)
        out.append((line if line is not None else k + 1, t, key_lines))
    return out


def glob_rows(pattern: str, fixes: str | None = None, method: str = "auto", options: Sequence[str] = ()) -> list[Row]:
    """Rows for the files matching `pattern` (sorted; `**` spans folders). `fixes`: the fixes file
    of each, with `{dir}` (the recording's folder), `{stem}` and `{name}` (its file name) replaced."""
    matches = sorted(p for p in globlib.glob(pattern, recursive=True) if Path(p).is_file())
    if not matches:
        raise NavinterpError(f"{pattern}: no file matches (and no manifest file of that name)")
    rows = []
    for k, m in enumerate(matches):
        p = Path(m)
        f = None
        if fixes is not None:
            try:
                f = Path(fixes.format(dir=str(p.parent), stem=p.stem, name=p.name))
            except (KeyError, IndexError, ValueError) as e:
                raise NavinterpError(f"--fixes {fixes!r}: {e!r} is not one of {{dir}}, {{stem}}, {{name}}") from None
        rows.append(check_row(Row(p, f, method, tuple(options), source=f"{pattern} (match {k + 1}: {p})")))
    return rows


def as_rows(items: Iterable[Row | Mapping[str, Any]]) -> list[Row]:
    """Rows given from Python: Row objects or mappings with the manifest's keys (paths relative to
    the current folder), each checked."""
    rows = []
    for k, item in enumerate(items):
        if isinstance(item, Row):
            rows.append(check_row(item) if not item.params else item)
            continue
        if not isinstance(item, Mapping):
            raise NavinterpError(f"row {k + 1}: a Row or a mapping with keys {', '.join(COLUMNS)}, not {item!r}")
        unknown = sorted(set(item) - set(COLUMNS))
        if unknown:
            raise NavinterpError(f"row {k + 1}: unknown key {unknown[0]!r}; the keys are {', '.join(COLUMNS)}")
        if not item.get("recording"):
            raise NavinterpError(f"row {k + 1}: no recording")
        fixes = item.get("fixes")
        rows.append(check_row(Row(Path(item["recording"]), Path(fixes) if fixes else None,
                                  item.get("method") or "auto", option_words(item.get("options"), f"row {k + 1}"),
                                  item.get("name"), source=f"row {k + 1} ({item['recording']})")))
    return rows
