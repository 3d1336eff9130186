"""Run folder names from override values: one path component, bounded, unique per override string."""

import os

import pytest
from conftest import run_train_script

from gesture_lit.infra.naming import MAX_NAME_CHARACTERS, safe_dirname


@pytest.mark.parametrize(
    "overrides",
    [
        "task_name=../../../x",
        "data.corpus.test_list=/data/lists/test.txt",
        "..",
        "title=naïve \\ spaces\t'quotes'",
        ",".join(f"key{i}=value{i}" for i in range(100)),
    ],
)
def test_a_folder_name_is_one_safe_bounded_component(overrides):
    name = safe_dirname(overrides)
    assert "/" not in name and "\\" not in name and name not in (".", "..")
    assert name.isascii() and len(name) <= MAX_NAME_CHARACTERS
    assert name != overrides  # changed, hence hashed
    assert safe_dirname(overrides + "1") != name


def test_plain_overrides_keep_their_readable_name():
    assert safe_dirname("model=baseline,seed=3") == "model=baseline,seed=3"
    assert safe_dirname("") == ""


def test_long_names_that_share_a_prefix_stay_different():
    base = ",".join(f"eval.seeds=[{','.join(map(str, range(200)))}]" for _ in range(2))
    assert safe_dirname(base + "a") != safe_dirname(base + "b")
    assert len(safe_dirname(base + "a")) == MAX_NAME_CHARACTERS


def run_folders(log):
    """Every folder under `log`, relative to it."""
    return sorted(os.path.relpath(root, log) for root, _, _ in os.walk(log))


@pytest.mark.slow
def test_train_py_keeps_the_run_folder_under_outputs_whatever_the_overrides(tmp_path):
    """trainer.max_steps=abc stops the run at its config check, after Hydra has made its folder."""
    seeds = "[" + ",".join(map(str, range(150))) + "]"  # a long override string
    arguments = ["experiment=tiny", "task_name=../../../../../../../x", f"eval.seeds={seeds}"]
    arguments += ["trainer.max_steps=abc", f"paths.log_dir={tmp_path / 'log'}"]
    result = run_train_script([*arguments, f"paths.cache_dir={tmp_path / 'cache'}"], timeout=120)
    assert "File name too long" not in result.stderr
    assert sorted(os.listdir(tmp_path)) == ["log"]  # nothing climbed out of paths.log_dir
    (day,) = os.listdir(tmp_path / "log" / "runs")
    (run,) = os.listdir(tmp_path / "log" / "runs" / day)
    assert run.startswith(tuple("0123456789")) and len(run) < 255
    assert (tmp_path / "log" / "runs" / day / run / ".hydra").is_dir()


@pytest.mark.slow
def test_a_parallel_sweep_names_its_job_folders_safely(tmp_path):
    """With the joblib launcher the folder name is resolved in a worker process."""
    pytest.importorskip("hydra_plugins.hydra_joblib_launcher")
    arguments = ["-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "experiment=tiny"]
    arguments += [f"task_name={tmp_path / 'abs' / 'path'},../../../../../y", "trainer.max_steps=abc"]
    arguments += [f"paths.log_dir={tmp_path / 'log'}", f"paths.cache_dir={tmp_path / 'cache'}"]
    result = run_train_script(arguments, timeout=300)
    assert sorted(os.listdir(tmp_path)) == ["log"], result.stderr[-2000:]
    (day,) = os.listdir(tmp_path / "log" / "multiruns")
    (sweep,) = os.listdir(tmp_path / "log" / "multiruns" / day)
    jobs = sorted(os.listdir(tmp_path / "log" / "multiruns" / day / sweep))
    jobs = [job for job in jobs if not job.startswith(".") and job != "multirun.yaml"]
    assert [job[:2] for job in jobs] == ["0_", "1_"], jobs
    for job in jobs:  # each job ran (and failed at the config check) in its own one-level folder
        assert (tmp_path / "log" / "multiruns" / day / sweep / job / "metrics.json").is_file()
