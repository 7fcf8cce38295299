"""Start-up: `navinterp --help` and `navinterp info` load neither scipy nor the estimators nor the
simulator; the subcommands they do not run are imported when called."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import click
import pytest

import navinterp
from navinterp.cli import LAZY_COMMANDS, main, run

SRC = str(Path(navinterp.__file__).parent.parent)
HEAVY = ("scipy", "navinterp.estimate.methods", "navinterp.sim.presets", "navinterp.calibration.accelerometer",
         "navinterp.report.html", "matplotlib", "pyarrow")


def _modules_after(argv: list[str]) -> set[str]:
    code = ("import json, sys\nfrom navinterp.cli import run\nimport contextlib, io\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = run({argv!r})\n"
            "assert rc == 0, rc\nprint(json.dumps(sorted(sys.modules)))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    return set(json.loads(r.stdout.strip().splitlines()[-1]))


def _loaded(mods: set[str]) -> list[str]:
    return [h for h in HEAVY if any(m == h or m.startswith(h + ".") for m in mods)]


def test_help_loads_no_heavy_module():
    assert _loaded(_modules_after(["--help"])) == []


def test_info_loads_no_heavy_module(tmp_path):
    p = tmp_path / "walk.log"
    p.write_text("933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9\n" * 50)
    assert _loaded(_modules_after(["info", str(p), "--rate", "74"])) == []


@pytest.mark.parametrize("name", sorted(LAZY_COMMANDS))
def test_the_listed_help_is_the_commands_own(name):
    """`navinterp --help` lists the lazy commands from LAZY_COMMANDS without importing them: the
    text there must be what the command itself says."""
    short = LAZY_COMMANDS[name][2]
    cmd = main.get_command(click.Context(main), name)
    assert cmd is not None and cmd.name == name
    for limit in (45, 80, 300):
        assert cmd.get_short_help_str(limit) == click.utils.make_default_short_help(short, limit)


def test_help_lists_every_command(capsys):
    assert run(["--help"]) == 0
    out = capsys.readouterr().out
    for name in ("info", "convert", *LAZY_COMMANDS):
        assert f"  {name} " in out
    assert run(["simulate", "--list"]) == 0
    assert "thesis-walk" in capsys.readouterr().out
