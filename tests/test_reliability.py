"""Resume after a crash, the divergence guard."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import torch
from conftest import REPO_ROOT, compose_config

from gesture_lit.models.base import TrainingDiverged
from gesture_lit.models.gan import GanModule
from gesture_lit.workflows.training import train

TINY_RUN = [
    "model=unrolled_cgan",
    "experiment=tiny",
    "trainer.max_steps=30",
    "trainer.val_check_interval=3",
    "trainer.deterministic=true",
    "reuse_trained=false",
    "eval.seeds=[0]",
]


def train_command(run_dir, cache, *extra):
    return [
        sys.executable,
        str(REPO_ROOT / "train.py"),
        *TINY_RUN,
        f"hydra.run.dir={run_dir}",
        f"paths.cache_dir={cache}",
        f"paths.log_dir={run_dir.parent}",
        *extra,
    ]


def generator_state(run_dir):
    state = torch.load(run_dir / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=True)
    return {k: v for k, v in state["state_dict"].items() if k.startswith("generator.")}, state["global_step"]


def evaluated(run_dir):
    metrics = json.loads((run_dir / "metrics.json").read_text())
    return metrics["evaluated_checkpoint"]["iteration"], metrics["test"]["kde_mean"], metrics


@pytest.mark.slow
def test_a_killed_run_continued_matches_an_uninterrupted_one(tmp_path, shared_cache):
    """Killed after its first checkpoint, a run continued by `resume=` (into a new folder) and one continued by
    the trained-model store (the same command run again, into the killed run's own folder, as a sweep run
    again does) both end with the uninterrupted run's generator, and evaluate its best dev checkpoint
    (eval.checkpoint=best: the best of the whole training, not of the continued part)."""
    env = dict(os.environ, GESTURE_LIT_ROOT=str(REPO_ROOT), OMP_NUM_THREADS="1")
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    resumed = tmp_path / "resumed"
    store_on = "reuse_trained=true"
    # 12 iterations (a checkpoint every 3, killed after the first), scored without the reference rows: the
    # four trainings stay short
    short = ["eval.checkpoint=best", "trainer.max_steps=12", "eval.references=false"]

    def run(run_dir, *extra):
        done = subprocess.run(
            train_command(run_dir, shared_cache, *short, *extra),
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert done.returncode == 0, done.stderr[-2000:]

    run(whole)
    process = subprocess.Popen(
        train_command(killed, shared_cache, *short, store_on),
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    checkpoint = killed / "checkpoints" / "last.ckpt"
    deadline = time.time() + 300
    while not checkpoint.exists() and process.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert not (killed / "metrics.json").exists(), "the run finished before it could be killed"
    _, step_at_kill = generator_state(killed)

    run(resumed, f"resume={killed}")
    run(killed, store_on)  # the killed command again: the store continues the killed training
    expected, expected_step = generator_state(whole)
    expected_iteration, expected_kde, _ = evaluated(whole)
    for continued in (resumed, killed):
        got, got_step = generator_state(continued)
        assert 0 < step_at_kill < got_step == expected_step
        for name in expected:
            torch.testing.assert_close(got[name], expected[name], rtol=0, atol=1e-6, msg=name)
        iteration, kde, metrics = evaluated(continued)
        assert metrics["iterations"] == 12 and metrics["resumed_from"] == str(checkpoint)
        assert iteration == expected_iteration and kde == pytest.approx(expected_kde, abs=1e-6)
    assert evaluated(killed)[2]["checkpoint_source"] == "trained"


def test_carried_checkpoints_keep_the_best_score_for_the_folder_that_continues(tmp_path):
    """Lightning restores a ModelCheckpoint's best score only from a checkpoint naming its own folder: the
    carried copies name the new one, so a continued run does not forget the best of the killed part."""
    from lightning.pytorch.callbacks import ModelCheckpoint

    from gesture_lit.workflows.checkpoint import carry_checkpoints

    old, new = tmp_path / "old" / "checkpoints", tmp_path / "new" / "checkpoints"
    old.mkdir(parents=True)
    key = "ModelCheckpoint{'monitor': 'val/kde'}"
    for name in ("last", "best"):
        state = {
            "state_dict": {"w": torch.zeros(1)},
            "callbacks": {
                key: {
                    "dirpath": str(old),
                    "best_model_score": torch.tensor(-60.0),
                    "best_model_path": str(old / "best.ckpt"),
                    "best_k_models": {str(old / "best.ckpt"): torch.tensor(-60.0)},
                    "kth_best_model_path": str(old / "best.ckpt"),
                    "last_model_path": "",
                }
            },
            "marker": name,
        }
        torch.save(state, old / f"{name}.ckpt")
    continued = carry_checkpoints(old / "last.ckpt", new)
    assert continued == new / "last.ckpt"
    for name in ("last", "best"):
        copy = torch.load(new / f"{name}.ckpt", weights_only=True)
        assert copy["marker"] == name
        callback = ModelCheckpoint(dirpath=str(new), monitor="val/kde", mode="max")
        callback.load_state_dict(copy["callbacks"][key])
        assert float(callback.best_model_score) == -60.0
        assert callback.best_model_path == str(new / "best.ckpt")
        assert list(callback.best_k_models) == [str(new / "best.ckpt")]
    assert torch.load(old / "best.ckpt", weights_only=True)["callbacks"][key]["dirpath"] == str(old)


def test_resume_from_a_folder_without_checkpoint_is_a_clear_error(tmp_path, shared_cache):
    cfg = compose_config([*TINY_RUN, f"resume={tmp_path / 'nothing'}"], tmp_path / "run", shared_cache)
    with pytest.raises(FileNotFoundError, match="nothing"):
        train(cfg)


def test_non_finite_loss_stops_training_and_marks_the_run_failed(tmp_path, shared_cache, monkeypatch):
    real_step = GanModule._generator_step

    def diverging_step(self, batch, opt_g):
        stats = real_step(self, batch, opt_g)
        if self.iteration >= 4:
            stats["g_loss"] = torch.tensor(float("nan"))
        return stats

    monkeypatch.setattr(GanModule, "_generator_step", diverging_step)
    cfg = compose_config(TINY_RUN, tmp_path, shared_cache)
    with pytest.raises(TrainingDiverged, match="iteration 4"):
        train(cfg)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "iteration 4" in metrics["error"]
    last_good = torch.load(metrics["last_good_checkpoint"], map_location="cpu", weights_only=True)
    assert last_good["global_step"] == 3 * GanModule(unroll_steps=2).steps_per_iteration


def test_rollback_continues_from_the_last_good_checkpoint_with_lower_learning_rates(
    tmp_path, shared_cache, monkeypatch
):
    real_step = GanModule._generator_step
    diverged = []

    def diverging_once(self, batch, opt_g):
        stats = real_step(self, batch, opt_g)
        if self.iteration == 4 and not diverged:
            diverged.append(self.iteration)
            stats["g_loss"] = torch.tensor(float("inf"))
        return stats

    monkeypatch.setattr(GanModule, "_generator_step", diverging_once)
    cfg = compose_config(
        [*TINY_RUN, "divergence.on_nan=rollback", "divergence.lr_factor=0.5"], tmp_path, shared_cache
    )
    metrics = train(cfg)
    assert diverged == [4]
    assert metrics["status"] in ("ok", "failed") and metrics["iterations"] == 30
    assert len(metrics["rollbacks"]) == 1 and "iteration 4" in metrics["rollbacks"][0]
    state = torch.load(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=True)
    for optimizer_state in state["optimizer_states"]:
        for group in optimizer_state["param_groups"]:
            assert group["lr"] == pytest.approx(0.5 * group["unscaled_lr"])


def test_a_store_entry_that_does_not_load_is_set_aside_and_trained_again(tmp_path, shared_cache, caplog):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.workflows import store as trained_models

    cfg = compose_config(["experiment=tiny"], tmp_path / "run", shared_cache)
    store = tmp_path / "run" / "log" / "trained" / trained_models.training_signature(cfg)
    store.mkdir(parents=True)
    (store / "done.json").write_text(json.dumps({"trained_in": "elsewhere"}))
    truncated = SHIPPED_CHECKPOINT.read_bytes()[:49152]
    (store / "model.ckpt").write_bytes(truncated)
    trained = []

    output_dir = tmp_path / "run"

    def fake_fit(resume_from):  # stands in for training: writes the run's last.ckpt
        trained.append(output_dir)
        (output_dir / "checkpoints").mkdir(parents=True)
        (output_dir / "checkpoints" / "last.ckpt").write_bytes(b"retrained")
        return "model", "trainer", {"evaluated_checkpoint": {"file": "last.ckpt"}, "trained_in": "here"}

    with caplog.at_level("WARNING", logger="gesture_lit.workflows.store"):
        _, _, facts = trained_models.fit_or_reuse(cfg, output_dir, fake_fit)
    assert trained and facts["checkpoint_source"] == "trained"
    assert (store / "model.ckpt").read_bytes() == b"retrained"
    (aside,) = store.glob("model.ckpt.corrupt-*")
    assert aside.read_bytes() == truncated
    (line,) = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert str(store / "model.ckpt") in line and aside.name in line and "\n" not in line


def test_resuming_from_a_truncated_checkpoint_names_the_file_in_one_line(tmp_path, shared_cache):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.workflows.checkpoint import CheckpointError
    from gesture_lit.workflows.training import resume_checkpoint

    killed = tmp_path / "killed"
    (killed / "checkpoints").mkdir(parents=True)
    last = killed / "checkpoints" / "last.ckpt"
    last.write_bytes(SHIPPED_CHECKPOINT.read_bytes()[:4096])
    for override in (f"resume={killed}", f"ckpt_path={last}"):
        cfg = compose_config([*TINY_RUN, override], tmp_path / "run", shared_cache)
        with pytest.raises(CheckpointError) as error:
            resume_checkpoint(cfg)
        assert str(last) in str(error.value) and "\n" not in str(error.value)


# ----------------------------------------------------------------------------------------------------------
# Resume continues the training it names, or refuses in one line (issue 34, defect 5)

SHORT_RUN = [*TINY_RUN, "trainer.max_steps=3", "eval.references=false"]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory, shared_cache):
    """A finished tiny training of 3 iterations (its checkpoints/last.ckpt stores its config)."""
    folder = tmp_path_factory.mktemp("short_run")
    train(compose_config(SHORT_RUN, folder, shared_cache))
    return folder


@pytest.mark.parametrize(
    "override, named",
    [
        ("gan.lr=0.05", "model.lr_generator 0.001 -> 0.05"),  # was recorded, and trained on at 0.001
        ("model=cgan", "model.unroll_steps 2 -> 0"),  # the unrolled CGAN's weights scored as CGAN*
        ("data.corpus.seed=5", "data.corpus.seed 0 -> 5"),  # another corpus
        ("net.hidden_size=16", "model.hidden_size 8 -> 16"),  # a load_state_dict traceback
        ("model=baseline", "model._target_"),
        ("trainer.val_check_interval=1", "trainer.val_check_interval 3 -> 1"),
    ],
)
def test_resume_refuses_changed_training_settings_naming_the_keys(
    short_run, tmp_path, shared_cache, override, named
):
    from gesture_lit.workflows.training import ResumeError, resume_checkpoint

    cfg = compose_config([*SHORT_RUN, override, f"resume={short_run}"], tmp_path, shared_cache)
    with pytest.raises(ResumeError) as error:
        resume_checkpoint(cfg)
    message = str(error.value)
    assert (
        named in message and str(short_run / "checkpoints" / "last.ckpt") in message and "\n" not in message
    )


def test_resume_allows_more_iterations_only(short_run, tmp_path, shared_cache):
    """trainer.max_steps below the checkpoint's trained nothing without a word; more continue it. Evaluation
    settings may change too."""
    from gesture_lit.workflows.training import ResumeError, resume_checkpoint

    last = str(short_run / "checkpoints" / "last.ckpt")
    for overrides in ([], ["trainer.max_steps=6"], ["eval.checkpoint=best", "noise=variating"]):
        cfg = compose_config([*SHORT_RUN, *overrides, f"resume={short_run}"], tmp_path, shared_cache)
        assert resume_checkpoint(cfg) == last
    cfg = compose_config([*SHORT_RUN, "trainer.max_steps=2", f"ckpt_path={last}"], tmp_path, shared_cache)
    with pytest.raises(ResumeError, match=r"trainer.max_steps=3: a continued training may only run more"):
        resume_checkpoint(cfg)


def test_resume_removes_the_temporaries_a_kill_left_beside_the_checkpoint(short_run, tmp_path, shared_cache):
    """Issue 34, 4: a kill -9 while a checkpoint was written left a hidden .last.ckpt.*.tmp for good."""
    from gesture_lit.workflows.training import resume_checkpoint

    process = subprocess.Popen([sys.executable, "-c", ""])
    process.wait()
    stale = short_run / "checkpoints" / f".last.ckpt.{process.pid}.k2x9q1zz.tmp"
    live = short_run / "checkpoints" / f".last.ckpt.{os.getpid()}.abcdefgh.tmp"  # a writer still running
    for path in (stale, live):
        path.write_bytes(b"half a checkpoint")
    resume_checkpoint(compose_config([*SHORT_RUN, f"resume={short_run}"], tmp_path, shared_cache))
    assert not stale.exists() and live.exists()
    live.unlink()


def test_a_refused_resume_is_one_line_exit_2_and_marks_the_run_failed(short_run, tmp_path, shared_cache):
    from conftest import run_train_script

    run = tmp_path / "run"
    arguments = [*SHORT_RUN, "gan.lr=0.05", f"resume={short_run}", f"hydra.run.dir={run}"]
    result = run_train_script([*arguments, f"paths.cache_dir={shared_cache}", f"paths.log_dir={tmp_path}"])
    output = result.stdout + result.stderr
    assert result.returncode == 2 and "Traceback" not in output, output[-3000:]
    (line,) = [line for line in output.splitlines() if line.startswith("train: ")]  # the runner's one line
    assert "ResumeError: resume: " in line and "model.lr_generator 0.001 -> 0.05" in line
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "model.lr_generator" in metrics["error"]
