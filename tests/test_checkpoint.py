"""A checkpoint is data: loading one runs no code from it, whatever its config says."""

import numpy as np
import pytest
import torch
from conftest import compose_config
from test_generate import tone_wav

from gesture_lit.commands.generate import main
from gesture_lit.workflows.checkpoint import CheckpointError, load_model, load_run
from gesture_lit.workflows.training import train


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory, shared_cache):
    folder = tmp_path_factory.mktemp("run")
    train(compose_config(["model=unrolled_cgan", "experiment=tiny"], folder, shared_cache))
    return folder / "checkpoints" / "last.ckpt"


def crafted(checkpoint, tmp_path, change) -> str:
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    change(state)
    path = tmp_path / "crafted.ckpt"
    torch.save(state, path)
    return str(path)


def test_a_config_naming_a_function_runs_nothing(checkpoint, tmp_path):
    target = tmp_path / "written_by_the_checkpoint"

    def point_the_corpus_at_a_writer(state):
        state["config"]["data"]["corpus"] = {
            "_target_": "gesture_lit.infra.atomic.write_text_atomic",
            "path": str(target),
            "text": "x",
        }

    path = crafted(checkpoint, tmp_path, point_the_corpus_at_a_writer)
    out = tmp_path / "out"
    wav = tone_wav(tmp_path / "speech.wav")
    assert main([f"ckpt={path}", f"audio={wav}", f"out={out}", "video=false", "samples=1"]) == 0
    assert not target.exists()
    # the export skeleton came from the checkpoint's stored data, not from the corpus
    assert (out / "speech_sample0.bvh").is_file() and np.isfinite(np.load(out / "speech_sample0.npy")).all()


@pytest.mark.parametrize(
    "target", ["builtins.print", "shutil.copyfile", "gesture_lit.infra.atomic.write_text_atomic"]
)
def test_a_model_class_outside_the_allow_list_is_refused(checkpoint, tmp_path, target, capsys):
    def rename_the_model(state):
        state["config"]["model"]["_target_"] = target

    path = crafted(checkpoint, tmp_path, rename_the_model)
    with pytest.raises(CheckpointError, match="not one of this package's models"):
        load_model(path)
    wav = tone_wav(tmp_path / "speech.wav")
    assert main([f"ckpt={path}", f"audio={wav}", f"out={tmp_path / 'o'}", "video=false"]) == 2
    assert "not one of this package's models" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_an_instantiator_in_the_hyper_parameters_is_refused(checkpoint, tmp_path):
    def add_instantiator(state):
        state["hyper_parameters"]["_instantiator"] = "builtins.print"

    with pytest.raises(CheckpointError, match="unexpected hyper-parameter"):
        load_model(crafted(checkpoint, tmp_path, add_instantiator))


def test_a_truncated_checkpoint_is_named_in_one_line(checkpoint, tmp_path):
    broken = tmp_path / "broken.ckpt"
    broken.write_bytes(checkpoint.read_bytes()[:4096])
    with pytest.raises(CheckpointError) as error:
        load_model(broken)
    message = str(error.value)
    assert str(broken) in message and "\n" not in message and "weights_only=False" not in message


def test_evaluation_settings_apply_and_training_ones_are_refused(checkpoint):
    stored = load_model(checkpoint)
    model = load_model(checkpoint, eval_noise="variating", F=20)
    assert (model.hparams.eval_noise, model.hparams.F) == ("variating", 20)
    assert stored.hparams.eval_noise == "repeat" and not model.training
    for a, b in zip(model.state_dict().values(), stored.state_dict().values()):
        assert torch.equal(a, b)
    with pytest.raises(ValueError, match="not evaluation settings"):
        load_model(checkpoint, unroll_steps=3)


def test_a_checkpoint_written_before_a_rename_loads_under_todays_names(checkpoint, tmp_path):
    def store_the_old_name(state):  # checkpoints written before issue 13 call F chunk_frames
        hparams = state["hyper_parameters"]
        hparams["chunk_frames"] = 30
        del hparams["F"]

    old = crafted(checkpoint, tmp_path, store_the_old_name)
    assert "chunk_frames" in torch.load(old, map_location="cpu", weights_only=True)["hyper_parameters"]
    model = load_model(old)
    assert model.hparams.F == 30 and "chunk_frames" not in model.hparams
    assert load_run(old, eval_noise="variating", F=20).model.hparams.F == 20  # set anew as today's name
    for a, b in zip(model.state_dict().values(), load_model(checkpoint).state_dict().values()):
        assert torch.equal(a, b)


def test_the_shipped_model_generates_as_the_default_run_does(tmp_path):
    """The shipped model is the default run's: its noise settings are what `python train.py` composes."""
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    model, config, _, _ = load_run(SHIPPED_CHECKPOINT)
    default = compose_config([], tmp_path, tmp_path / "cache").model
    settings = (model.hparams.eval_noise, model.hparams.F, model.hparams.p_repeat)
    assert settings == (default.eval_noise, default.F, default.p_repeat)
    assert config["noise"]["F"] == default.F


def test_a_run_with_every_model_option_saves_a_checkpoint_that_loads_as_data(tmp_path, shared_cache):
    options = ["net.skeleton_output=true", "gan.ema_decay=0.9", "gan.mode_seeking_weight=0.5"]
    metrics = train(compose_config(["experiment=tiny", *options], tmp_path, shared_cache))
    model = load_model(tmp_path / "checkpoints" / "last.ckpt")  # weights_only: plain values only inside
    assert model.generator_ema is not None and model.hparams.skeleton_output
    assert metrics["test"]["bone_length_error"]["mean"] < 0.5  # cm: the skeleton layer keeps the bones


def test_a_file_that_is_not_a_checkpoint_is_one_line_without_torchs_advice(tmp_path, capsys):
    import fractions
    import pickle
    import zipfile

    files = {
        "random.ckpt": lambda p: p.write_bytes(np.random.default_rng(0).bytes(5000)),
        "text.ckpt": lambda p: p.write_text("hello"),
        "pickle.ckpt": lambda p: p.write_bytes(pickle.dumps({"state_dict": {}})),
        "other.zip": lambda p: zipfile.ZipFile(p, "w").close(),
        "objects.ckpt": lambda p: torch.save({"state_dict": {}, "third": fractions.Fraction(1, 3)}, p),
    }
    wav = tone_wav(tmp_path / "speech.wav")
    for name, write in files.items():
        path = tmp_path / name
        write(path)
        with pytest.raises(CheckpointError) as error:
            load_model(path)
        message = str(error.value)
        assert message.startswith(f"{path}: not a") and "\n" not in message
        assert not any(advice in message.lower() for advice in ("weights_only", "weights only", "\x1b"))
        assert main([f"ckpt={path}", f"audio={wav}", f"out={tmp_path / 'o'}", "video=false"]) == 2
        assert capsys.readouterr().err == f"generate: {message}\n"


def test_a_generation_checkpoint_takes_the_evaluation_settings_of_the_run_that_ships_it(tmp_path):
    """A Proposed run that reused the unrolled CGAN's stored model ships it generating as the run was
    evaluated: the settings replace the stored ones in the hyper-parameters and in the config."""
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.workflows.checkpoint import read_checkpoint, write_generation_checkpoint

    target = write_generation_checkpoint(
        SHIPPED_CHECKPOINT, tmp_path / "g.ckpt", {"eval_noise": "repeat", "F": 20, "p_repeat": None}
    )
    state = read_checkpoint(target)
    assert (state["hyper_parameters"]["eval_noise"], state["hyper_parameters"]["F"]) == ("repeat", 20)
    assert (state["config"]["model"]["eval_noise"], state["config"]["model"]["F"]) == ("repeat", 20)
    assert state["hyper_parameters"]["p_repeat"] == 0.5  # None: kept
    model, _, _, _ = load_run(target)
    assert (model.hparams.eval_noise, model.hparams.F) == ("repeat", 20)
