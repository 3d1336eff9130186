"""experiment=paper is exactly the paper's model: every option that is not in the paper is off there; the data
group offers only real corpora, each on the shared base."""

from conftest import compose_config


def test_paper_preset_turns_every_deviation_off(tmp_path):
    cfg = compose_config(["experiment=paper"], tmp_path, tmp_path / "cache")
    assert cfg.net.skeleton_output is False
    assert cfg.gan.ema_decay is None
    assert cfg.gan.mode_seeking_weight == 0.0 and cfg.gan.variety_weight == 0.0
    assert cfg.model.discriminator_standardize is False
    assert cfg.model.lr_generator == cfg.model.lr_discriminator == 1e-4
    assert cfg.gan.unroll_steps == 10 and cfg.gan.gradient_clip is None
    assert cfg.data.chunk_frames is None and cfg.data.motion_scaling == "per_dimension"
    assert cfg.eval.checkpoint == "last"


def test_model_options_reach_the_model_config(tmp_path):
    cfg = compose_config(
        ["net.skeleton_output=true", "gan.ema_decay=0.99", "gan.variety_weight=2", "gan.lr_generator=3e-4"],
        tmp_path,
        tmp_path / "cache",
    )
    assert cfg.model.skeleton_output is True and cfg.model.ema_decay == 0.99
    assert cfg.model.variety_weight == 2 and cfg.model.lr_generator == 3e-4


def test_train_help_offers_only_real_options_of_each_group():
    """The data options' shared base (conf/data_base.yaml) is not a choice of its own."""
    from conftest import run_train_script

    result = run_train_script(["--help"], timeout=120)
    assert result.returncode == 0, result.stderr
    (data,) = [line for line in result.stdout.splitlines() if line.startswith("data: ")]
    assert data == "data: folder, synthetic, takeuchi"
    assert "_base" not in result.stdout


def test_every_corpus_option_keeps_the_shared_base(tmp_path):
    for option in ("synthetic", "folder", "takeuchi"):
        cfg = compose_config([f"data={option}"], tmp_path, tmp_path / "cache")
        assert cfg.data._target_ == "gesture_lit.data.datamodule.GestureDataModule"
        assert cfg.data.fps == 20.0 and len(cfg.data.joints) == 11 and cfg.data.batch_size == 32
