"""No import cycles: every module of the package imports first, in its own fresh interpreter (an
import cycle shows only when one of its modules is imported before the others, so importing them
all in one process, as the other tests do, hides it); and the module-level imports of the package
form no cycle."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import navinterp

PACKAGE = Path(navinterp.__file__).parent


def _modules() -> list[str]:
    out = []
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__main__":
            continue
        out.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


def _import_alone(module: str) -> tuple[str, int, str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(PACKAGE.parent), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, env=env,
                       timeout=120)
    return module, r.returncode, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""


def test_the_module_list_is_complete():
    mods = _modules()
    assert "navinterp.estimate.cli" in mods and "navinterp.calibration.cli" in mods
    assert "navinterp.attitude.smoother" in mods and "navinterp.cli" in mods
    assert len(mods) > 60


def test_every_module_imports_first_in_a_fresh_interpreter():
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(_import_alone, _modules()))
    failed = [f"{m}: {err}" for m, rc, err in results if rc != 0]
    assert not failed, "\n".join(failed)


def _top_level_imports(path: Path, module: str) -> set[str]:
    """The package modules `module` imports at import time (module level, not inside functions or
    `if TYPE_CHECKING`), as dotted names of modules of the package."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    base = module.split(".") if is_package else module.split(".")[:-1]
    found: set[str] = set()
    known = set(_modules())

    def add(name: str) -> None:
        while name and name not in known:  # `from .x import f`: the module x, or the package
            name = name.rpartition(".")[0]
        if name:
            found.add(name)

    for node in tree.body:
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("navinterp"):
                    add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = ".".join(base[:len(base) - node.level + 1])
                target = f"{parent}.{node.module}" if node.module else parent
            else:
                target = node.module or ""
            if not target.startswith("navinterp"):
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                add(sub if sub in known else target)
    found.discard(module)
    return found


def test_no_cycle_among_module_level_imports():
    """Edges from a package to its own submodules (an `__init__` re-exporting them) and from a
    submodule to its own package's `__init__` names are how packages work; any other cycle is one
    that only works in some import orders."""
    graph = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(PACKAGE.parent).with_suffix("").parts
        mod = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        if parts[-1] == "__main__":
            continue
        graph[mod] = {d for d in _top_level_imports(f, mod)
                      if not d.startswith(mod + ".") and not mod.startswith(d + ".")}
    assert "navinterp.estimate.cli" in graph and "navinterp.cli_options" in graph["navinterp.estimate.cli"]
    cycles = []
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                cycles.append(" -> ".join([*stack[stack.index(d):], d]))
            elif d not in state:
                visit(d, [*stack, d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "\n".join(cycles)
