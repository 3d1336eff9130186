"""The model shipped inside the package: generation on a fresh install, with no run and no corpus."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT, compose_config
from test_generate import tone_wav

from gesture_lit.data.bvh import load_bvh
from gesture_lit.data.skeleton import joint_parents, link_lengths
from gesture_lit.pretrained import SHIPPED_CHECKPOINT, SHIPPED_FACTS
from gesture_lit.workflows.checkpoint import load_model, read_checkpoint
from gesture_lit.workflows.ship import ship
from gesture_lit.workflows.training import train


def test_the_shipped_model_is_small_and_carries_what_generation_needs():
    assert SHIPPED_CHECKPOINT.is_file(), "the package ships gesture_lit/pretrained/default.ckpt"
    assert SHIPPED_CHECKPOINT.stat().st_size < 5e6
    state = read_checkpoint(SHIPPED_CHECKPOINT)
    assert not any(k.startswith("discriminator.") for k in state["state_dict"])
    assert {"scalers", "skeleton"} <= set(state["GestureDataModule"])
    facts = json.loads(SHIPPED_FACTS.read_text())
    assert facts["command"].startswith("python train.py") and facts["test"]["kde_mean"] < 0
    load_model(SHIPPED_CHECKPOINT)


@pytest.mark.slow
def test_generate_on_a_fresh_install_uses_the_shipped_model_and_keeps_its_bones(tmp_path):
    wav = tone_wav(tmp_path / "speech.wav", seconds=3.0)
    out = tmp_path / "out"
    command = [sys.executable, str(REPO_ROOT / "generate.py"), f"audio={wav}", f"out={out}", "video=false"]
    # run from an empty folder: no outputs/ with runs, no corpus
    result = subprocess.run(
        command + [f"outputs={tmp_path / 'none'}"], cwd=tmp_path, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert "using the model shipped with gesture-lit" in result.stderr
    template = load_bvh(out / "speech_sample0.bvh")
    names = list(read_checkpoint(SHIPPED_CHECKPOINT)["config"]["data"]["joints"])
    parents = joint_parents(template, names)
    exported = link_lengths(
        template.positions(translation_channels=False)[:1, template.index(names)].reshape(1, -1), parents
    )[0]
    for k in range(3):
        generated = link_lengths(np.load(out / f"speech_sample{k}.npy"), parents)
        assert np.abs(generated - exported).mean() < 1.0  # cm, as the issue asks


def test_ship_writes_a_generation_checkpoint_that_loads(tmp_path, shared_cache):
    run = tmp_path / "run"
    train(
        compose_config(
            ["experiment=tiny", "net.skeleton_output=true", "gan.ema_decay=0.9"], run, shared_cache
        )
    )
    (run / ".hydra").mkdir(exist_ok=True)
    (run / ".hydra" / "overrides.yaml").write_text("- experiment=tiny\n- paths.log_dir=/somewhere\n")
    metrics = json.loads((run / "metrics.json").read_text())
    (run / "metrics.json").write_text(json.dumps({**metrics, "status": "failed"}))
    with pytest.raises(ValueError, match="not shipping"):
        ship(run, checkpoint=tmp_path / "m.ckpt", facts_path=tmp_path / "m.json")
    (run / "metrics.json").write_text(json.dumps({**metrics, "status": "ok"}))  # a tiny run is no result
    checkpoint, facts = ship(run, checkpoint=tmp_path / "m.ckpt", facts_path=tmp_path / "m.json")
    full, slim = load_model(run / "checkpoints" / "last.ckpt"), load_model(checkpoint)
    for key, value in slim.state_dict().items():
        if key.startswith("discriminator."):
            continue  # not shipped: generation never runs it
        assert np.array_equal(value.numpy(), full.state_dict()[key].numpy())
    assert checkpoint.stat().st_size < 0.6 * (run / "checkpoints" / "last.ckpt").stat().st_size
    assert json.loads(facts.read_text())["command"] == "python train.py experiment=tiny"


def test_a_run_that_reused_a_trained_model_ships_the_store_entry(tmp_path, shared_cache):
    store = tmp_path / "store"
    overrides = ["experiment=tiny", "net.skeleton_output=true", f"paths.log_dir={store}"]
    train(compose_config(overrides, tmp_path / "first", shared_cache))
    run = tmp_path / "second"
    metrics = train(compose_config(overrides + ["task_name=again"], run, shared_cache))
    assert metrics["checkpoint_source"].startswith("reused") and not (run / "checkpoints").exists()
    (run / ".hydra").mkdir(exist_ok=True)
    (run / ".hydra" / "overrides.yaml").write_text("- experiment=tiny\n- task_name=again\n")
    checkpoint, facts = ship(run, checkpoint=tmp_path / "m.ckpt", facts_path=tmp_path / "m.json")
    (entry,) = store.glob("trained/*/model.ckpt")
    stored, slim = load_model(entry), load_model(checkpoint)
    generator = {k: v for k, v in slim.state_dict().items() if not k.startswith("discriminator.")}
    assert all(np.array_equal(v.numpy(), stored.state_dict()[k].numpy()) for k, v in generator.items())
    assert json.loads(facts.read_text())["command"] == "python train.py experiment=tiny"


def test_shipping_takes_the_runs_plain_settings_and_refuses_a_resolvers(tmp_path):
    """Issue 34, rough edges: ${oc.env:HOME} in a run's .hydra/config.yaml was resolved on the maintainer's
    machine into the shipped checkpoint."""
    from gesture_lit.workflows.ship import evaluation_settings

    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    config = run / ".hydra" / "config.yaml"
    config.write_text(
        "noise:\n  kind: variating\n  F: 40\nmodel:\n  eval_noise: ${noise.kind}\n  F: ${noise.F}\n  p_repeat: 0.5\n"
    )
    assert evaluation_settings(run) == {"eval_noise": "variating", "F": 40, "p_repeat": 0.5}
    config.write_text("model:\n  eval_noise: repeat\n  F: ${oc.env:HOME}\n")
    with pytest.raises(
        ValueError, match=r"config.yaml: model.F is '\$\{oc.env:HOME\}', not a value of the run"
    ):
        evaluation_settings(run)


def test_the_shipping_command_refuses_an_unfinished_run_in_one_line(tmp_path, capsys):
    """`python -m gesture_lit.commands.pretrained run=<folder>` is a Hydra app: a run that has not finished (no
    metrics.json) is one line and exit status 2, and the shipped files stay as they were."""
    from gesture_lit.commands.pretrained import main

    before = SHIPPED_FACTS.read_bytes()
    (tmp_path / "run").mkdir()
    assert main([f"run={tmp_path / 'run'}"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("pretrained: ") and "metrics.json" in line
    assert main([]) == 2 and "run=<finished run folder> is required" in capsys.readouterr().err
    assert main([f"run={tmp_path / 'run'}", "which=middle"]) == 2
    assert SHIPPED_FACTS.read_bytes() == before
