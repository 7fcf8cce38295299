#!/usr/bin/env bash
# The whole test suite: Rust tests and lints, Python lint, Python tests (which use the installed
# package, so it is reinstalled from this checkout first, with the test extras).
set -euo pipefail
cd "$(dirname "$0")/.."
python -m pip install --quiet ".[test]"
cargo fmt --all --check
cargo test --workspace --quiet
cargo clippy --workspace --all-targets --quiet -- -D warnings
python -m ruff check python tests benchmarks
python -m pytest -q tests
