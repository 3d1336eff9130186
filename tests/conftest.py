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


@pytest.fixture(scope="session")
def shared_cache(tmp_path_factory) -> Path:
    """One cache folder (synthetic corpora + features) for the whole test session."""
    return tmp_path_factory.mktemp("cache")


def compose_config(overrides: list[str], output_dir: Path, cache_dir: Path):
    """The training config as `python train.py <overrides>` would compose it, with its folders redirected."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(str(REPO_ROOT / "conf"), version_base="1.3"):
        return compose(
            "train",
            overrides=[
                f"paths.output_dir={output_dir}",
                f"paths.cache_dir={cache_dir}",
                f"paths.log_dir={output_dir}/log",
                *overrides,
            ],
        )


def run_train_script(arguments: list[str], timeout: float = 600):
    """`python train.py <arguments>` in a subprocess from the repository root (1 torch thread)."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, GESTURE_LIT_ROOT=str(REPO_ROOT), OMP_NUM_THREADS="1")
    command = [sys.executable, str(REPO_ROOT / "train.py"), *arguments]
    return subprocess.run(command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=timeout)
