"""The package is typed: a py.typed marker, and stubs of the Rust extension that name every
function and constant it exports with the same parameters (mypy.stubtest in scripts/test.sh checks
the rest: defaults, kinds)."""

import ast
import inspect
from pathlib import Path

import navinterp
import navinterp._core as core

PACKAGE = Path(navinterp.__file__).parent


def _stub() -> dict[str, ast.AST]:
    tree = ast.parse((PACKAGE / "_core.pyi").read_text(encoding="utf-8"))
    out: dict[str, ast.AST] = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
    return out


def test_py_typed_marker():
    assert (PACKAGE / "py.typed").is_file()


def test_stub_names_every_export():
    runtime = {n for n in dir(core) if not n.startswith("__")}
    stub = {n for n in _stub() if not n.startswith("_")}
    assert runtime == stub


def test_stub_parameters_match():
    stub = _stub()
    for name in dir(core):
        obj = getattr(core, name)
        if name.startswith("__") or not callable(obj) or isinstance(obj, type):
            continue
        node = stub[name]
        assert isinstance(node, ast.FunctionDef)
        params = [a.arg for a in node.args.args] + [a.arg for a in node.args.kwonlyargs]
        assert params == list(inspect.signature(obj).parameters), name
