"""Output sets: the files one command wrote into one folder, listed in `manifest.json` with their
SHA-256, the inputs' names and SHA-256 and the navinterp version (no times: identical inputs give
identical bytes). The manifest is written last, so a folder with a manifest whose hashes all match
is a complete set; anything else (no manifest, a file missing, changed or cut short) is refused by
`verify_set`, and so by `read_solution` and `navinterp report`.

`OutputSet(folder, command=..., inputs=..., overwrite=...)` checks the folder before any work: a
folder holding files that are not a previous set needs `overwrite`; an input that the set would
replace is refused. `with out:` then removes the previous set (manifest first), the files are
written (each atomically, see `atomic`), and on leaving the block the manifest is written. A failure
or Ctrl-C inside the block removes what was written so far: no manifest, so no set.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import NavinterpError
from .atomic import is_temporary, sha256, write_text

MANIFEST = "manifest.json"
CONTENT = "navinterp output set"
FORMAT_VERSION = 1


def _load(folder: Path) -> dict[str, Any]:
    """The manifest of `folder`, checked for its shape (not the files' hashes)."""
    p = folder / MANIFEST
    if not p.is_file():
        raise NavinterpError(f"{folder}: no {MANIFEST}, so not a complete navinterp output set (written by an "
                             "interrupted or failed run, an older navinterp, or by hand); run the command again")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise NavinterpError(f"{p}: not a readable manifest ({e})") from None
    files = d.get("files") if isinstance(d, dict) else None
    if not isinstance(d, dict) or d.get("content") != CONTENT or not isinstance(files, dict) or not all(
            isinstance(v, dict) and isinstance(v.get("sha256"), str) for v in files.values()):
        raise NavinterpError(f"{p}: not a navinterp manifest (needs content = {CONTENT!r} and files with sha256)")
    for name in files:
        if Path(name).name != name or name in ("", ".", "..", MANIFEST):
            raise NavinterpError(f"{p}: file name {name!r} is not a plain file name in the folder")
    return d


def verify_set(folder: str | Path) -> dict[str, Any]:
    """The manifest of a complete, consistent output set; NavinterpError naming the first problem."""
    folder = Path(folder)
    d = _load(folder)
    for name, entry in sorted(d["files"].items()):
        f = folder / name
        if not f.is_file():
            raise NavinterpError(f"{f}: listed in {MANIFEST} but missing; the set is incomplete")
        size = entry.get("bytes")
        if (size is not None and f.stat().st_size != size) or sha256(f) != entry["sha256"]:
            raise NavinterpError(f"{f}: does not match its SHA-256 in {MANIFEST} (changed, or cut short, "
                                 "since it was written); the set is inconsistent")
    return d


def previous_set(folder: Path) -> dict[str, Any] | None:
    """The manifest of a previous set in `folder` (complete or not), or None when there is none."""
    try:
        return _load(folder)
    except NavinterpError:
        return None


def _entry(path: Path) -> dict[str, Any]:
    return {"sha256": sha256(path), "bytes": path.stat().st_size}


def check_folder(folder: Path) -> None:
    """An output folder: absent (its parent then must be a folder), or a folder."""
    if folder.exists():
        if not folder.is_dir():
            raise NavinterpError(f"{folder}: is not a folder; give a folder for the output set")
        return
    parent = folder
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise NavinterpError(f"{folder}: cannot create the folder, {parent} is a file")


class OutputSet:
    """One command's output files in `folder` (see the module text)."""

    def __init__(self, folder: str | Path, *, command: str, inputs: Iterable[tuple[str, str | Path]] = (),
                 names: Sequence[str] = (), overwrite: bool = False):
        """`inputs`: (role, path) of each input file; `names`: the file names the command may write
        (an input among them, or in the previous set, is refused)."""
        self.folder = Path(folder)
        self.command = command
        check_folder(self.folder)
        self.previous = previous_set(self.folder) if self.folder.is_dir() else None
        old = set(self.previous["files"]) if self.previous else set()
        if self.folder.is_dir() and not overwrite:
            foreign = sorted(p.name for p in self.folder.iterdir()
                             if p.name != MANIFEST and p.name not in old and not is_temporary(p.name))
            if foreign:
                shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
                raise NavinterpError(f"{self.folder}: holds files that are not a navinterp output set ({shown}); "
                                     "give --overwrite (overwrite=True) to write into it anyway, or another folder")
        for name in names:
            p = self.folder / name
            if p.exists() and not p.is_file():
                raise NavinterpError(f"{p}: is a folder (or not a regular file) where this command writes a file; "
                                     "move it away or write to another folder")
        taken = old | set(names) | {MANIFEST}
        here = self.folder.resolve()
        self.inputs = []
        for role, given in inputs:
            p = Path(given)
            if p.resolve().parent == here and p.name in taken:
                raise NavinterpError(f"{p}: the {role} is a file of the output set in {self.folder}, which this "
                                     "run replaces; copy it elsewhere or write to another folder")
            self.inputs.append({"role": role, "name": p.name, "sha256": sha256(p)})
        self.written: list[Path] = []

    def file(self, name: str) -> Path:
        """The path of output file `name` in the folder, registered as part of the set."""
        p = self.folder / name
        if p not in self.written:
            self.written.append(p)
        return p

    def __enter__(self) -> OutputSet:
        self.folder.mkdir(parents=True, exist_ok=True)
        (self.folder / MANIFEST).unlink(missing_ok=True)  # from here on the folder is no set
        for name in sorted(self.previous["files"]) if self.previous else []:
            (self.folder / name).unlink(missing_ok=True)
        for p in self.folder.iterdir():
            if is_temporary(p.name):  # left by a killed run
                p.unlink(missing_ok=True)
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.commit()
            return
        for p in self.written:
            with contextlib.suppress(OSError):
                p.unlink(missing_ok=True)

    def commit(self) -> Path:
        """Write `manifest.json` (every file of the set with its SHA-256, the inputs' SHA-256, the
        version) last, once every registered file is written; returns its path."""
        missing = [p for p in self.written if not p.is_file()]
        if missing:
            raise NavinterpError(f"{missing[0]}: registered in the output set but not written")
        manifest = {
            "content": CONTENT,
            "format_version": FORMAT_VERSION,
            "navinterp_version": __version__,
            "command": self.command,
            "inputs": self.inputs,
            "files": {p.name: _entry(p) for p in sorted(self.written, key=lambda p: p.name)},
        }
        return write_text(self.folder / MANIFEST, json.dumps(manifest, indent=2, sort_keys=True) + "\n")


def add_to_set(folder: str | Path, paths: Sequence[Path]) -> Path:
    """List `paths` (files in the set's folder, e.g. a report written later) in its manifest."""
    folder = Path(folder)
    d = verify_set(folder)
    for p in paths:
        d["files"][p.name] = _entry(p)
    return write_text(folder / MANIFEST, json.dumps(d, indent=2, sort_keys=True) + "\n")


def drop_from_set(folder: str | Path, names: Sequence[str]) -> None:
    """Take `names` out of the manifest before they are rewritten (then `add_to_set` them again)."""
    folder = Path(folder)
    d = verify_set(folder)
    if any(n in d["files"] for n in names):
        for n in names:
            d["files"].pop(n, None)
        write_text(folder / MANIFEST, json.dumps(d, indent=2, sort_keys=True) + "\n")
