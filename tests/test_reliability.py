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
from gesture_lit.training import train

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


@pytest.mark.slow
def test_a_killed_run_resumed_matches_an_uninterrupted_one(tmp_path, shared_cache):
    env = dict(os.environ, GESTURE_LIT_ROOT=str(REPO_ROOT), OMP_NUM_THREADS="1")
    whole, killed, resumed = tmp_path / "whole", tmp_path / "killed", tmp_path / "resumed"
    done = subprocess.run(
        train_command(whole, shared_cache), env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-2000:]

    process = subprocess.Popen(
        train_command(killed, shared_cache), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    checkpoint = killed / "checkpoints" / "last.ckpt"
    deadline = time.time() + 300
    while not checkpoint.exists() and process.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert not (killed / "metrics.json").exists(), "the run finished before it could be killed"
    _, step_at_kill = generator_state(killed)

    again = subprocess.run(
        train_command(resumed, shared_cache, f"resume={killed}"),
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert again.returncode == 0, again.stderr[-2000:]
    expected, expected_step = generator_state(whole)
    got, got_step = generator_state(resumed)
    assert 0 < step_at_kill < got_step == expected_step
    for name in expected:
        torch.testing.assert_close(got[name], expected[name], rtol=0, atol=1e-6, msg=name)
    assert json.loads((resumed / "metrics.json").read_text())["iterations"] == 30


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
    from gesture_lit import store as trained_models
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    cfg = compose_config(["experiment=tiny"], tmp_path / "run", shared_cache)
    store = tmp_path / "run" / "log" / "trained" / trained_models.training_signature(cfg)
    store.mkdir(parents=True)
    (store / "done.json").write_text(json.dumps({"trained_in": "elsewhere"}))
    truncated = SHIPPED_CHECKPOINT.read_bytes()[:49152]
    (store / "model.ckpt").write_bytes(truncated)
    trained = []

    output_dir = tmp_path / "run"

    def fake_fit():  # stands in for training: writes the run's last.ckpt
        trained.append(output_dir)
        (output_dir / "checkpoints").mkdir(parents=True)
        (output_dir / "checkpoints" / "last.ckpt").write_bytes(b"retrained")
        return "model", "trainer", {"evaluated_checkpoint": {"file": "last.ckpt"}, "trained_in": "here"}

    with caplog.at_level("WARNING", logger="gesture_lit.store"):
        _, _, facts = trained_models.fit_or_reuse(cfg, output_dir, fake_fit)
    assert trained and facts["checkpoint_source"] == "trained"
    assert (store / "model.ckpt").read_bytes() == b"retrained"
    (aside,) = store.glob("model.ckpt.corrupt-*")
    assert aside.read_bytes() == truncated
    (line,) = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert str(store / "model.ckpt") in line and aside.name in line and "\n" not in line


def test_resuming_from_a_truncated_checkpoint_names_the_file_in_one_line(tmp_path, shared_cache):
    from gesture_lit.checkpoint import CheckpointError
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.training import resume_checkpoint

    killed = tmp_path / "killed"
    (killed / "checkpoints").mkdir(parents=True)
    last = killed / "checkpoints" / "last.ckpt"
    last.write_bytes(SHIPPED_CHECKPOINT.read_bytes()[:4096])
    for override in (f"resume={killed}", f"ckpt_path={last}"):
        cfg = compose_config([*TINY_RUN, override], tmp_path / "run", shared_cache)
        with pytest.raises(CheckpointError) as error:
            resume_checkpoint(cfg)
        assert str(last) in str(error.value) and "\n" not in str(error.value)
