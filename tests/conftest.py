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


def run_table1_script(arguments: list[str], tmp_path: Path, timeout: float = 600) -> Path:
    """`python sweeps/table1.py <arguments>` into `tmp_path/out`, its logs and cache in `tmp_path` too (1 torch
    thread a job); checks that it ran to its table and returns the results folder."""
    import os
    import subprocess
    import sys

    out = tmp_path / "out"
    command = [sys.executable, str(REPO_ROOT / "sweeps" / "table1.py"), *arguments, f"out={out}"]
    command += [f"paths.log_dir={tmp_path / 'logs'}", f"paths.cache_dir={tmp_path / 'cache'}"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=timeout)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "total wall time" in result.stderr
    assert result.stdout.split() == [str(out / "table1.md"), str(out / "table1.csv")]  # the files written
    return out
