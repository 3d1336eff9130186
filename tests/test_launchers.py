"""Sweeps on a job scheduler: the SLURM launcher config (conf/hydra/launcher/slurm.yaml) and a tiny Table 1
through Hydra's submitit launcher, run by submitit's local executor (the same launcher code as on SLURM, each
job a process of its own started by submitit)."""

import csv
import json
import os
import subprocess
import sys

import pytest
from conftest import REPO_ROOT, run_table1_script

from gesture_lit.infra.launchers import slurm_gpus
from gesture_lit.workflows.table import ROW_ORDER

pytest.importorskip(
    "hydra_plugins.hydra_submitit_launcher", reason="needs the launchers extra (make installs it)"
)


def slurm_launcher(overrides: list[str], tmp_path) -> dict:
    """conf/hydra/launcher/slurm.yaml as `python train.py -m hydra/launcher=slurm <overrides>` resolves it."""
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    from gesture_lit.infra import naming

    naming.register_resolvers()
    with initialize_config_dir(str(REPO_ROOT / "conf"), version_base="1.3"):
        cfg = compose(
            "train",
            overrides=["hydra/launcher=slurm", f"paths.log_dir={tmp_path}", *overrides],
            return_hydra_config=True,
        )
    HydraConfig.instance().set_config(cfg)
    return OmegaConf.to_container(cfg.hydra.launcher, resolve=True)


def test_the_slurm_launcher_config_asks_for_what_the_run_uses(tmp_path):
    cpu = slurm_launcher([], tmp_path)
    assert cpu["_target_"].endswith("submitit_launcher.SlurmLauncher")
    assert cpu["partition"] is None  # the cluster's default partition unless one is named
    assert (cpu["timeout_min"], cpu["cpus_per_task"], cpu["gpus_per_node"]) == (360, 1, None)
    assert (cpu["array_parallelism"], cpu["max_num_timeout"], cpu["mem_gb"]) == (32, 3, 8)
    assert cpu["submitit_folder"] == f"{cpu['submitit_folder'].split('/.submitit/')[0]}/.submitit/%j"
    gpu = slurm_launcher(["trainer=gpu", "experiment=paper", "torch_threads=4"], tmp_path)
    assert (gpu["gpus_per_node"], gpu["cpus_per_task"]) == (1, 4)
    assert slurm_launcher(["trainer=gpu", "trainer.devices=2"], tmp_path)["gpus_per_node"] == 2
    named = slurm_launcher(["hydra.launcher.partition=a100", "hydra.launcher.timeout_min=720"], tmp_path)
    assert (named["partition"], named["timeout_min"]) == ("a100", 720)


def test_the_gpus_a_job_asks_for_follow_the_trainer():
    assert slurm_gpus("cpu", 2) is None  # trainer=ddp on CPUs: no GPU line
    assert [slurm_gpus("gpu", d) for d in (1, 4, "2", -1, "auto", [0, 1, 2], "0,1")] == [1, 4, 2, 1, 1, 3, 2]
    assert slurm_gpus("cuda", 1) == 1


def test_the_slurm_config_writes_the_sbatch_settings_it_names(tmp_path):
    """The sbatch script submitit writes for a 25-job sweep (the Proposed rows) from the resolved config."""
    from submitit.slurm.slurm import _make_sbatch_string

    launcher = slurm_launcher(["trainer=gpu", "hydra.launcher.partition=gpu"], tmp_path)
    script = _make_sbatch_string(
        "python -m submitit.core._submit",
        tmp_path,
        job_name=launcher["name"],
        partition=launcher["partition"],
        time=launcher["timeout_min"],
        cpus_per_task=launcher["cpus_per_task"],
        gpus_per_node=launcher["gpus_per_node"],
        mem=f"{launcher['mem_gb']}GB",
        signal_delay_s=launcher["signal_delay_s"],
        array_parallelism=launcher["array_parallelism"],
        map_count=25,
    )
    for line in [
        "#SBATCH --partition=gpu",
        "#SBATCH --time=360",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --gpus-per-node=1",
        "#SBATCH --mem=8GB",
        "#SBATCH --array=0-24%25",
        "#SBATCH --signal=USR2@120",
    ]:
        assert line in script.splitlines(), script
    assert "#SBATCH --job-name=gesture-lit-" in script


@pytest.mark.slow
def test_a_tiny_table1_through_the_submitit_launcher(tmp_path):
    """`python sweeps/table1.py hydra/launcher=submitit_local seed=0 experiment=tiny ablations=false`, with the
    baseline made to fail (a setting only it checks): the job folders, the failed job's record and the table
    are those of the joblib and basic launchers, and submitit's logs lie in the sweep folders."""
    arguments = [
        "hydra/launcher=submitit_local",
        "hydra.launcher.timeout_min=20",
        "seed=0",
        "experiment=tiny",
    ]
    arguments += ["ablations=false", "baseline.autoencoder_iterations=-1"]  # the GAN jobs never read it
    out = run_table1_script(arguments, tmp_path, timeout=900)

    jobs = {
        sweep: sorted(p.name for p in (out / sweep).iterdir() if p.name[0].isdigit())
        for sweep in ("models", "proposed", "diffusion")
    }
    assert [name.split("_")[0] for name in jobs["models"]] == ["0", "1", "2"]
    assert [name.split("_")[0] for name in jobs["proposed"]] == ["0", "1", "2", "3", "4"]
    assert [name.split("_")[0] for name in jobs["diffusion"]] == ["0"]
    for sweep, names in jobs.items():
        for name in names:
            assert (out / sweep / name / ".hydra" / "overrides.yaml").is_file()
            assert (out / sweep / name / "metrics.json").is_file()
        logs = list((out / sweep / ".submitit").glob("*/*_log.out"))
        assert len(logs) == len(names)  # one submitit job (its stdout) per job folder

    (baseline,) = [n for n in jobs["models"] if "model=baseline" in n]
    record = json.loads((out / "models" / baseline / "metrics.json").read_text())
    assert record["status"] == "failed" and "autoencoder_iterations" in record["error"]
    assert "Traceback" in (out / "models" / baseline / "error.txt").read_text()

    with open(out / "table1.csv", newline="") as f:
        rows = {r["row"]: r for r in csv.DictReader(f)}
    assert list(rows) == [*ROW_ORDER, "Diffusion"]
    assert (
        rows["Baseline"]["status"].startswith("failed")
        and "autoencoder_iterations" in rows["Baseline"]["status"]
    )
    for name in rows:
        if name != "Baseline":
            assert (
                rows[name]["status"].startswith(("ok", "failed")) and "Error" not in rows[name]["status"]
            ), rows[name]
    assert float(rows["Ground Truth"]["kde_mean"]) < 0
    proposed = [json.loads(p.read_text()) for p in sorted((out / "proposed").glob("*/metrics.json"))]
    assert len(proposed) == 5 and all(m["checkpoint_source"].startswith("reused") for m in proposed)


@pytest.mark.slow
def test_a_sweep_through_the_slurm_launcher_on_a_stand_in_cluster(tmp_path):
    """`python train.py -m hydra/launcher=slurm ...` with sbatch / srun / sacct standing in for a cluster
    (tests/fake_slurm.py): conf/hydra/launcher/slurm.yaml's script is submitted as one array, each job runs in
    SLURM's environment (Lightning sees a SLURM job) and writes its usual folder, the failing one its record."""
    from fake_slurm import install

    fake = install(tmp_path / "bin")
    env = dict(
        os.environ,
        PATH=f"{fake}{os.pathsep}{os.environ['PATH']}",
        FAKE_SLURM_LOG=str(tmp_path / "sbatch"),
        OMP_NUM_THREADS="1",
        GESTURE_LIT_ROOT=str(REPO_ROOT),
    )
    sweep = tmp_path / "sweep"
    command = [sys.executable, str(REPO_ROOT / "train.py"), "-m", "hydra/launcher=slurm"]
    command += ["experiment=tiny", "model=cgan,baseline", "baseline.autoencoder_iterations=-1"]
    command += [f"hydra.sweep.dir={sweep}", f"paths.log_dir={tmp_path / 'logs'}"]
    command += [f"paths.cache_dir={tmp_path / 'cache'}", "hydra.launcher.partition=cpu"]
    result = subprocess.run(command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=600)
    # the sweep ran to its end; its exit status is the failed job's (bad input: 2), as every command's multirun
    assert result.returncode == 2, result.stderr[-3000:]

    (script,) = (tmp_path / "sbatch").glob("*.sh")
    lines = script.read_text().splitlines()
    for line in ["#SBATCH --array=0-1%2", "#SBATCH --partition=cpu", "#SBATCH --time=360"]:
        assert line in lines, lines
    assert "#SBATCH --cpus-per-task=1" in lines and not [x for x in lines if "gpus" in x]
    assert [x for x in lines if x.startswith("srun ")], lines

    jobs = sorted(p for p in sweep.iterdir() if p.name[0].isdigit())
    assert [p.name.split("_")[0] for p in jobs] == ["0", "1"]
    gan, baseline = (json.loads((p / "metrics.json").read_text()) for p in jobs)
    assert gan["status"] == "ok" and gan["test"]["kde_mean"] < 0 and gan["row"] == "CGAN*"
    assert baseline["status"] == "failed" and "autoencoder_iterations" in baseline["error"]
    logs = {p.parent.name: p.read_text() for p in (sweep / ".submitit").glob("4200_*/4200_*_0_log.out")}
    assert sorted(logs) == ["4200_0", "4200_1"]  # each array task's own log, named by its SLURM id
    assert "SLURM auto-requeueing enabled" in logs["4200_0"]  # Lightning ran inside a SLURM job
    assert "run folder:" in logs["4200_0"]  # and train.py's own lines are there
    assert gan["checkpoint_source"] == "trained"

    # the same command again (a sweep restarted): a second array, whose GAN job reuses the stored model
    again = subprocess.run(command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 2, again.stderr[-3000:]
    assert len(list((tmp_path / "sbatch").glob("*.sh"))) == 2
    gan = json.loads((jobs[0] / "metrics.json").read_text())
    assert gan["status"] == "ok" and gan["checkpoint_source"].startswith("reused")
