"""Shared test fixtures: where the real datasets live, and small helpers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATASETS = Path(os.environ.get("NAVINTERP_DATASETS", REPO.parent / "shared" / "datasets"))


@pytest.fixture(scope="session")
def datasets() -> Path:
    """../shared/datasets (or $NAVINTERP_DATASETS). CI sets NAVINTERP_REQUIRE_DATASETS=1 so that a
    missing folder fails instead of skipping."""
    if not DATASETS.is_dir():
        if os.environ.get("NAVINTERP_REQUIRE_DATASETS"):
            pytest.fail(f"datasets folder {DATASETS} is missing")
        pytest.skip(f"datasets folder {DATASETS} is missing (set NAVINTERP_DATASETS)")
    return DATASETS
