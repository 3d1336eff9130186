"""experiment=paper is exactly the paper's model: every option that is not in the paper is off there; the data
group offers only real corpora, each on the shared base."""

import pytest
from conftest import compose_config
from omegaconf import open_dict


def test_paper_preset_turns_every_deviation_off(tmp_path):
    cfg = compose_config(["experiment=paper"], tmp_path, tmp_path / "cache")
    assert cfg.net.skeleton_output is False
    assert cfg.gan.ema_decay is None
    assert cfg.gan.mode_seeking_weight == 0.0 and cfg.gan.variety_weight == 0.0
    assert cfg.model.discriminator_standardize is False and cfg.model.discriminator_velocity is False
    assert cfg.model.lr_generator == cfg.model.lr_discriminator == 1e-4
    assert cfg.gan.unroll_steps == 10 and cfg.gan.gradient_clip is None
    assert cfg.data.train_crop_frames is None and cfg.data.motion_scaling == "per_dimension"
    assert cfg.eval.checkpoint == "last"
    assert cfg.model.lr_schedule == "constant" and cfg.model.variety_window is None
    assert cfg.baseline.lr_autoencoder == 1e-4  # Kucherenko et al.'s


def test_model_options_reach_the_model_config(tmp_path):
    cfg = compose_config(
        ["net.skeleton_output=true", "gan.ema_decay=0.99", "gan.variety_weight=2", "gan.lr_generator=3e-4"],
        tmp_path,
        tmp_path / "cache",
    )
    assert cfg.model.skeleton_output is True and cfg.model.ema_decay == 0.99
    assert cfg.model.variety_weight == 2 and cfg.model.lr_generator == 3e-4


def test_a_learning_rate_schedule_is_part_of_the_signature_and_a_constant_rate_keeps_the_old_one(tmp_path):
    from gesture_lit.workflows.store import training_signature

    def signature(*overrides):
        return training_signature(compose_config(list(overrides), tmp_path, tmp_path / "cache"))

    constant = signature()
    cosine = signature("gan.lr_schedule=cosine")
    assert cosine != constant != signature("gan.lr_schedule=cosine", "trainer.max_steps=200") != cosine
    # a constant rate has no schedule length: the signature is the one before the option existed
    cfg = compose_config([], tmp_path, tmp_path / "cache")
    del cfg.model.lr_schedule, cfg.model.lr_schedule_iterations
    assert training_signature(cfg) == constant


def test_a_variety_window_reaches_the_model_and_the_signature_and_null_keeps_the_old_one(tmp_path):
    from gesture_lit.workflows.store import training_signature

    cfg = compose_config(["gan.variety_window=20"], tmp_path, tmp_path / "cache")
    assert cfg.model.variety_window == 20
    whole = compose_config([], tmp_path, tmp_path / "cache")
    assert whole.model.variety_window is None
    assert training_signature(cfg) != training_signature(whole)
    # null trains what the code trained before the option existed: the signature is that one
    before = compose_config([], tmp_path, tmp_path / "cache")
    del before.model.variety_window
    assert training_signature(before) == training_signature(whole)


def test_a_velocity_discriminator_reaches_the_model_and_the_signature_and_off_keeps_the_old_one(tmp_path):
    from gesture_lit.workflows.store import training_signature

    on = compose_config(["gan.discriminator_velocity=true"], tmp_path, tmp_path / "cache")
    off = compose_config(["gan.discriminator_velocity=false"], tmp_path, tmp_path / "cache")
    assert on.model.discriminator_velocity is True and off.model.discriminator_velocity is False
    assert training_signature(on) != training_signature(off)
    # off trains what the code trained before the option existed: the signature is that one
    del off.model.discriminator_velocity
    assert training_signature(off) == training_signature(
        compose_config(["gan.discriminator_velocity=false"], tmp_path, tmp_path / "cache")
    )


def test_the_chunk_length_is_part_of_the_training_signature_only_when_training_uses_it(tmp_path):
    from gesture_lit.workflows.store import training_signature

    def signature(*overrides):
        return training_signature(compose_config(list(overrides), tmp_path, tmp_path / "cache"))

    # generating with other chunk lengths reuses one trained model ...
    assert signature("noise.F=20") == signature("noise.F=40")
    # ... but a model trained with variating noise is another model for each F
    assert signature("model.train_noise=variating", "noise.F=20") != signature(
        "model.train_noise=variating", "noise.F=40"
    )
    assert signature("model.train_noise=variating") != signature("noise.F=40")


def test_the_embedded_corpus_trains_one_signature_wherever_the_repository_is(tmp_path):
    from gesture_lit.workflows.store import training_signature

    def signature(folder, *overrides):
        return training_signature(compose_config(list(overrides), folder, folder / "cache"))

    # two clones: the embedded corpus lies in each clone's own cache, and is the same corpus
    assert signature(tmp_path / "clone_a") == signature(tmp_path / "clone_b")
    # real corpora in two folders outside the cache are two corpora
    real = "data=folder"
    assert signature(tmp_path, real, f"data.corpus.root={tmp_path}/a") != signature(
        tmp_path, real, f"data.corpus.root={tmp_path}/b"
    )
    # and a different embedded corpus is a different signature
    assert signature(tmp_path / "clone_a", "data.corpus.seed=1") != signature(tmp_path / "clone_a")


def test_ablation_runs_name_their_table_rows(tmp_path):
    from omegaconf import OmegaConf

    from gesture_lit.workflows.training import table_row

    def row(**hparams):
        defaults = dict(unroll_steps=5, unroll_style="paper", eval_noise="repeat", train_noise="repeat", F=40)
        model = {"_target_": "gesture_lit.models.gan.GanModule"} | defaults | hparams
        return table_row(OmegaConf.create({"model": model}))

    assert row() == "Unrolled-CGAN*"
    assert row(unroll_steps=0) == "CGAN*"
    assert row(unroll_style="kept") == "CGAN (k D steps kept)"
    assert row(unroll_style="official") == "Unrolled-CGAN (official schedule)"
    assert row(eval_noise="variating") == "Proposed (F=40)**"
    assert (
        row(eval_noise="variating", train_noise="variating")
        == "Proposed (F=40, trained with variating noise)"
    )
    assert row(unroll_steps=0, unroll_style="kept") == "CGAN*"  # k = 0: no D steps to keep


def test_train_help_offers_only_real_options_of_each_group():
    """The data options' shared base (conf/data_base.yaml) is not a choice of its own."""
    from conftest import run_train_script

    result = run_train_script(["--help"], timeout=120)
    assert result.returncode == 0, result.stderr
    (data,) = [line for line in result.stdout.splitlines() if line.startswith("data: ")]
    assert data == "data: beat, folder, genea2020, genea2022, synthetic, synthetic_v2, takeuchi, zeggs"
    assert "data_base" not in result.stdout


def test_every_corpus_option_keeps_the_shared_base(tmp_path):
    for option in ("synthetic", "folder", "takeuchi", "genea2020", "genea2022", "beat", "zeggs"):
        cfg = compose_config([f"data={option}"], tmp_path, tmp_path / "cache")
        assert cfg.data._target_ == "gesture_lit.data.datamodule.GestureDataModule"
        assert (
            cfg.data.fps == 20.0 and cfg.data.skeleton in cfg.data.skeleton_maps and cfg.data.batch_size == 32
        )
        assert len(cfg.data.skeleton_maps.paper) == 11 and cfg.data.joints is None


def test_a_setting_of_another_model_does_not_change_a_models_training_signature(tmp_path):
    from gesture_lit.workflows.store import training_signature

    def signature(*overrides):
        return training_signature(compose_config(list(overrides), tmp_path, tmp_path / "cache"))

    gan, baseline = "model=unrolled_cgan", "model=baseline"
    assert signature(gan, "baseline.lr_autoencoder=0.5") == signature(gan)
    assert signature(baseline, "gan.lr=0.5", "net.hidden_size=8") == signature(baseline)
    # ... while what the model uses does
    assert signature(baseline, "baseline.lr_autoencoder=0.5") != signature(baseline)
    assert signature(gan, "gan.lr=0.5") != signature(gan)
    assert signature(gan, "net.hidden_size=8") != signature(gan)


@pytest.mark.parametrize(
    "key, override",
    [
        ("discriminator_windows", "gan.discriminator_windows=[5,20]"),
        ("discriminator_window_head", "gan.discriminator_windows=[5,20] gan.discriminator_window_head=mlp"),
        ("feature_matching_weight", "gan.feature_matching_weight=10"),
        ("r1_weight", "gan.r1_weight=1"),
        ("r1_lazy", "gan.r1_weight=1 gan.r1_lazy=true"),
        ("mismatched_speech_weight", "gan.mismatched_speech_weight=1"),
        ("mismatched_speech_shift", "gan.mismatched_speech_weight=1 gan.mismatched_speech_shift=6"),
        ("speech_context_frames", "net.speech_context_frames=9"),
        ("validation_samples", "model.validation_samples=3"),
        ("ema_warmup", "gan.ema_warmup=4"),
    ],
)
def test_a_later_gan_option_reaches_the_model_and_off_keeps_the_old_signature(key, override, tmp_path):
    from gesture_lit.workflows.store import training_signature

    on = compose_config(override.split(), tmp_path, tmp_path / "cache")
    off = compose_config([], tmp_path, tmp_path / "cache")
    assert on.model[key] != off.model[key]
    assert training_signature(on) != training_signature(off)
    # off trains what the code trained before the option existed: the signature is that one
    before = compose_config([], tmp_path, tmp_path / "cache")
    with open_dict(before):
        del before.model[key]
        if key == "discriminator_windows":  # the weight and head of its windows came with it or later
            del before.model.discriminator_window_weight
            del before.model.discriminator_window_head
    assert training_signature(before) == training_signature(off)
    if key == "mismatched_speech_weight":  # its shift came later
        with open_dict(before):
            del before.model.mismatched_speech_shift
        assert training_signature(before) == training_signature(off)
    if key == "discriminator_window_head":  # the windowed D of the LSTM head keeps its earlier signature
        windowed = compose_config(["gan.discriminator_windows=[5,20]"], tmp_path, tmp_path / "cache")
        earlier = compose_config(["gan.discriminator_windows=[5,20]"], tmp_path, tmp_path / "cache")
        with open_dict(earlier):
            del earlier.model.discriminator_window_head
        assert training_signature(earlier) == training_signature(windowed)
    paper = compose_config(["experiment=paper"], tmp_path, tmp_path / "cache")
    assert paper.model[key] == off.model[key]  # off in the paper preset
