"""Shared pytest fixtures."""

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
REAL_DATA = REPO_ROOT.parent / "shared" / "data" / "real"


@pytest.fixture
def real_data_dir() -> Path:
    """`../shared/data/real` beside the checkout; tests using it skip where it is absent (users' clones)."""
    if not REAL_DATA.is_dir():
        pytest.skip(f"real test recordings not found at {REAL_DATA} (only developers and CI have them)")
    return REAL_DATA
