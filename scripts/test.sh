#!/usr/bin/env bash
# The whole test suite: Rust tests and lints, Python lint and type check, the documentation build,
# Python tests (which use the installed package, so it is reinstalled from this checkout first,
# with the test extras).
set -euo pipefail
cd "$(dirname "$0")/.."
python -m pip install --quiet ".[test]"
cargo fmt --all --check
cargo test --workspace --quiet
cargo clippy --workspace --all-targets --quiet -- -D warnings
python -m ruff check python tests benchmarks
python -m mypy  # the whole package, configured in pyproject.toml ([tool.mypy])
python -m mypy.stubtest navinterp._core  # the stub _core.pyi against the built extension
docs_site="$(mktemp -d)"
trap 'rm -rf "$docs_site"' EXIT
python -m mkdocs build --strict --quiet -d "$docs_site"  # the API reference from the docstrings, offline
python -m pytest -q tests
