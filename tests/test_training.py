"""End-to-end smoke runs of every model config on a tiny synthetic corpus, and a Hydra multirun."""

import json

import numpy as np
import pytest
import torch
from conftest import compose_config, run_train_script
from omegaconf import OmegaConf

from gesture_lit.workflows.training import train


@pytest.mark.parametrize("model", ["cgan", "unrolled_cgan", "proposed", "baseline", "diffusion"])
def test_each_model_config_trains_and_writes_metrics(model, tmp_path, shared_cache):
    cfg = compose_config([f"model={model}", "experiment=tiny"], tmp_path, shared_cache)
    metrics = train(cfg)
    written = json.loads((tmp_path / "metrics.json").read_text())
    assert written["test"]["kde_mean"] == pytest.approx(metrics["test"]["kde_mean"])
    assert written["iterations"] == cfg.trainer.max_steps
    assert written["test"]["n_sequences"] == 2
    assert len(written["test"]["kde_per_seed"]) == 2
    assert (tmp_path / "checkpoints" / "last.ckpt").is_file()
    events = list((tmp_path / "tb").glob("events.out.tfevents.*"))
    assert events
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags, scalars = set(), set()
    for event_file in events:
        accumulator = EventAccumulator(str(event_file))
        accumulator.Reload()
        tags |= set(accumulator.Tags()["images"])
        scalars |= set(accumulator.Tags()["scalars"])
    assert {"test/generated_vs_real", "test/speed_wrists"} <= tags
    if model in ("cgan", "unrolled_cgan", "proposed"):  # what D says of real and fake poses at validation
        assert {"val/d_real_train", "val/d_real_dev", "val/d_fake_dev"} <= scalars
    checkpoint = torch.load(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert checkpoint["config"]["model"]["_target_"] == cfg.model._target_
    assert "GestureDataModule" in checkpoint and "scalers" in checkpoint["GestureDataModule"]
    motion = written["test"]["motion"]
    assert set(motion["hellinger"]) == {"all", "shoulders", "wrists"}
    assert all(0.0 <= h <= 1.0 for h in motion["hellinger"].values())
    assert 0.0 <= motion["mode_tv"] <= 1.0 and 0.0 <= motion["mode_tv_of_real_data"] <= 1.0
    assert motion["rule_accuracy_on_real"] == 1.0
    assert {p.name for p in (tmp_path / "figures").glob("*.png")} == {
        "speed_all.png",
        "speed_shoulders.png",
        "speed_wrists.png",
        "generated_vs_real.png",
    }
    # the measures the model-quality issue asks for, beside the references that bracket them
    assert 0.0 <= written["test"]["bone_length_error"]["mean"] <= written["test"]["bone_length_error"]["p95"]
    assert {"phrase_agreement", "beat_error_s"} <= set(motion["speech_timing"])
    references = written["references"]
    assert set(references) == {"true_sampler", "mismatched_real_motion"}
    assert references["true_sampler"]["bone_length_error"]["mean"] < 0.5
    standard = written["test"]["gesture_metrics"]
    assert standard["fgd"] >= 0.0 and 0.0 <= standard["cca"] <= 1.0 + 1e-9
    assert standard["fgd_extractor"] == written["fgd_extractor"]["key"]
    assert written["ground_truth"]["gesture_metrics"]["fgd"] == pytest.approx(0.0, abs=1e-6)
    assert "fgd" in references["true_sampler"]["gesture_metrics"]
    # the timing score beside BC, for the model, the references and the ground truth (gesture_lit.eval.synchrony)
    assert {"bc", "timing", "timing_gain", "timing_accents"} <= set(standard)
    assert all("timing" in references[r]["gesture_metrics"] for r in references)
    assert "timing" in written["ground_truth"]["gesture_metrics"]
    assert {"fgd", "fgd_raw", "bc", "timing"} <= set(
        written["dev_last"]
    )  # logged at validation (TensorBoard val/)
    if model == "baseline":
        assert written["test"]["noise_spread"] == 0.0
        assert motion["diversity"] == 0.0
        assert standard["l1_sample_diversity"] == pytest.approx(0.0, abs=1e-9)
    else:
        assert written["test"]["noise_spread"] > 0.0
    if model == "diffusion":  # an iteration is its 8 denoising steps, each updating the moving average
        assert written["row"] == "Diffusion" and written["train"]["denoising_loss"] > 0.0
        assert checkpoint["global_step"] == 8 * cfg.trainer.max_steps
        assert int(checkpoint["state_dict"]["ema_updates"]) == 8 * cfg.trainer.max_steps
    elif model != "baseline":
        assert 0.0 < written["train"]["d_real"] < 1.0
    if model == "proposed":
        assert cfg.model.eval_noise == "variating"


def test_seed_zero_is_honoured(tmp_path, shared_cache):
    results = []
    for run in ("a", "b"):
        cfg = compose_config(
            ["model=cgan", "experiment=tiny", "seed=0", "trainer.deterministic=true"],
            tmp_path / run,
            shared_cache,
        )
        results.append(train(cfg)["test"]["kde_per_seed"])
    assert results[0] == results[1]


@pytest.mark.slow
def test_multirun_sweep_over_noise_chunk_length(tmp_path, shared_cache):
    """Issue 36: the design card's `python train.py -m noise.F=...` (no model named) gives the Proposed rows,
    one per F, from one trained model (the second job reuses the first one's)."""
    result = run_train_script(
        [
            "-m",
            "noise.F=20,30",
            "experiment=tiny",
            f"paths.log_dir={tmp_path}",
            f"paths.cache_dir={shared_cache}",
        ]
    )
    assert result.returncode == 0, result.stderr[-3000:]
    metrics = sorted(tmp_path.glob("multiruns/*/*/*/metrics.json"))
    assert [p.parent.name for p in metrics] == [
        "0_experiment=tiny,noise.F=20",
        "1_experiment=tiny,noise.F=30",
    ]
    runs = [json.loads(path.read_text()) for path in metrics]
    assert [run["row"] for run in runs] == ["Proposed (F=20)**", "Proposed (F=30)**"]
    assert all(run["status"] in ("ok", "failed") for run in runs)
    assert runs[1]["trained_in"] == runs[0]["trained_in"]  # one trained model, evaluated twice
    # Lightning's records reach the run log through Hydra's handlers, once (it trained in the first job)
    log = (metrics[0].parent / "train.log").read_text()
    assert log.count("GPU available: False") == 1, log[-2000:]


@pytest.mark.slow
def test_ddp_with_two_cpu_processes(tmp_path, shared_cache):
    run_dir = tmp_path / "run"
    result = run_train_script(
        [
            "experiment=tiny",
            "trainer=ddp",
            "trainer.devices=2",
            f"hydra.run.dir={run_dir}",
            f"paths.cache_dir={shared_cache}",
        ]
    )
    assert result.returncode == 0, result.stderr[-3000:]
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["iterations"] == 4
    assert (run_dir / "checkpoints" / "last.ckpt").is_file()
    assert "train_ddp_process_1.log" in {p.name for p in run_dir.iterdir()}


def test_runs_differing_only_in_evaluation_settings_share_one_trained_model(tmp_path, shared_cache):
    store = tmp_path / "store"
    first = compose_config(
        ["model=unrolled_cgan", "experiment=tiny", f"paths.log_dir={store}"], tmp_path / "a", shared_cache
    )
    second = compose_config(
        ["model=proposed", "noise.F=20", "experiment=tiny", f"paths.log_dir={store}"],
        tmp_path / "b",
        shared_cache,
    )
    third = compose_config(
        ["model=unrolled_cgan", "experiment=tiny", "seed=1", f"paths.log_dir={store}"],
        tmp_path / "c",
        shared_cache,
    )
    on_dev = compose_config(
        ["model=unrolled_cgan", "experiment=tiny", "eval.split=dev", f"paths.log_dir={store}"],
        tmp_path / "d",
        shared_cache,
    )
    a, b, c, d = train(first), train(second), train(third), train(on_dev)
    assert a["checkpoint_source"] == "trained" and c["checkpoint_source"] == "trained"
    # scored on the dev split (eval.split=dev: what settings are tuned on), with the same trained model
    assert d["checkpoint_source"].startswith("reused") and d["split"] == "dev" and "test" not in d
    assert d["dev"]["n_frames"] != a["test"]["n_frames"]  # other utterances
    assert d["ground_truth"]["kde_mean"] != a["ground_truth"]["kde_mean"]
    assert b["checkpoint_source"].startswith("reused")
    assert b["row"] == "Proposed (F=20)**" and a["row"] == "Unrolled-CGAN*"
    assert b["iterations"] == a["iterations"]
    assert not (tmp_path / "b" / "checkpoints").exists()  # nothing was trained in the reusing run
    assert len(list(store.glob("trained/*/model.ckpt"))) == 2
    # every run, the reusing one included, is in TensorBoard's HParams tab with its settings and results
    for run, metrics in ((tmp_path / "a", a), (tmp_path / "b", b)):
        hparams, scalars = tensorboard_hparams(run / "tb")
        assert hparams["model._target_"] == "gesture_lit.models.gan.GanModule" and hparams["seed"] == 0
        assert scalars["hparam/test_kde"] == pytest.approx(metrics["test"]["kde_mean"], rel=1e-5)
        assert {"hparam/noise_spread", "hparam/real_spread", "hparam/bone_length_error"} <= set(scalars)
    assert tensorboard_hparams(tmp_path / "b" / "tb")[0]["noise.F"] == 20


def tensorboard_hparams(folder) -> tuple[dict, dict]:
    """(the hyper-parameters of the HParams plugin's session, the hparam/ scalars) in a TensorBoard folder."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
    from tensorboard.plugins.hparams import plugin_data_pb2

    hparams, scalars = {}, {}
    for path in sorted(folder.glob("events.out.tfevents.*")):
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                if value.metadata.plugin_data.plugin_name == "hparams" and value.tag.endswith(
                    "session_start_info"
                ):
                    data = plugin_data_pb2.HParamsPluginData.FromString(value.metadata.plugin_data.content)
                    for key, v in data.session_start_info.hparams.items():
                        hparams[key] = v.number_value if v.HasField("number_value") else v.string_value
                elif value.tag.startswith("hparam/"):
                    scalars[value.tag] = (
                        value.tensor.float_val[0] if value.HasField("tensor") else value.simple_value
                    )
    assert hparams, f"no HParams session in {folder}"
    return hparams, scalars


def test_lightning_prints_no_advertising(tmp_path, capfd, caplog):
    import logging

    import lightning as L
    from lightning.pytorch.loggers import TensorBoardLogger

    from gesture_lit.workflows.training import NoAdvertising, quiet_lightning_tips

    def tips(**trainer_options) -> str:
        with caplog.at_level(logging.INFO):
            L.Trainer(logger=TensorBoardLogger(tmp_path), enable_progress_bar=False, **trainer_options)
        said = capfd.readouterr().err + caplog.text
        caplog.clear()
        return "\n".join(line for line in said.splitlines() if "Tip:" in line)

    for name in ("lightning.pytorch.utilities.rank_zero", "lightning.fabric.utilities.rank_zero"):
        for f in [f for f in logging.getLogger(name).filters if isinstance(f, NoAdvertising)]:
            logging.getLogger(name).removeFilter(f)
    if not tips():
        pytest.skip("this Lightning release advertises nothing")
    quiet_lightning_tips()
    assert tips() == ""


@pytest.mark.slow
def test_a_failing_multirun_job_is_recorded_and_the_sweep_goes_on(tmp_path, shared_cache):
    result = run_train_script(
        [
            "-m",
            "model=cgan",
            "experiment=tiny",
            "trainer.max_steps=0,2",
            f"paths.log_dir={tmp_path}",
            f"paths.cache_dir={shared_cache}",
        ]
    )
    # the sweep ran to its end; its exit status is the failed job's (bad input: 2), its one line names it
    assert result.returncode == 2, result.stderr[-3000:]
    assert [line for line in result.stderr.splitlines() if line.startswith("train: ") and "max_steps" in line]
    jobs = sorted(tmp_path.glob("multiruns/*/*/*/metrics.json"))
    assert len(jobs) == 2
    failed, ok = (json.loads(p.read_text()) for p in jobs)
    assert failed["status"] == "failed" and "max_steps" in failed["error"]
    assert ok["status"] in ("ok", "failed") and "test" in ok


def test_frame_strips_draw_any_skeleton_and_never_cost_the_results(tmp_path, caplog):
    from types import SimpleNamespace

    from gesture_lit.workflows.training import log_clip

    joints = ["spine", "spine.001", "upper_arm.L", "forearm.L"]  # no name the fixed chains know
    datamodule = SimpleNamespace(settings=SimpleNamespace(fps=20.0, joints=joints), parents=[-1, 0, 1, 2])
    rng = np.random.default_rng(0)
    motion = rng.normal(size=(30, 12)).cumsum(axis=0)
    log_clip({0: [motion], 1: [motion + 1]}, [motion], datamodule, [], "model", tmp_path / "figures")
    assert (tmp_path / "figures" / "generated_vs_real.png").stat().st_size > 1000
    # a motion that cannot be drawn (wrong number of columns): a warning, no exception, no figure
    log_clip({0: [motion[:, :5]]}, [motion[:, :5]], datamodule, [], "model", tmp_path / "other")
    assert "no frame strip" in caplog.text and not (tmp_path / "other").exists()


def test_eval_checkpoint_best_evaluates_the_best_dev_checkpoint(tmp_path, shared_cache):
    from conftest import compose_config

    from gesture_lit.eval.evaluate import evaluate_model, reference_bandwidth
    from gesture_lit.eval.kde import kde_log_density
    from gesture_lit.workflows.checkpoint import load_model
    from gesture_lit.workflows.training import build_datamodule, train

    cfg = compose_config(
        ["experiment=tiny", "eval.checkpoint=best", "trainer.max_steps=6", "reuse_trained=false"],
        tmp_path,
        shared_cache,
    )
    metrics = train(cfg)
    assert metrics["evaluated_checkpoint"]["file"] == "best.ckpt"
    assert metrics["evaluated_checkpoint"]["iteration"] in (2, 4, 6)
    best = load_model(tmp_path / "checkpoints" / "best.ckpt")
    datamodule = build_datamodule(cfg)
    again = evaluate_model(best, datamodule, "test", list(cfg.eval.seeds))
    assert again["kde_mean"] == pytest.approx(metrics["test"]["kde_mean"])
    # every row is also scored at one bandwidth, the one chosen for real motion that is not the test's
    fixed = metrics["test"]["kde_fixed_bandwidth"]
    assert fixed["bandwidth"] == reference_bandwidth(datamodule, "test", list(cfg.eval.seeds))
    assert metrics["ground_truth"]["kde_fixed_bandwidth"]["bandwidth"] == fixed["bandwidth"]
    real = np.concatenate(again["_real"])
    by_hand = [
        kde_log_density(np.concatenate(again["_samples"][s]), real, fixed["bandwidth"]).mean()
        for s in cfg.eval.seeds
    ]
    assert fixed["per_seed"] == pytest.approx(by_hand) and fixed["mean"] == pytest.approx(np.mean(by_hand))
    with pytest.raises(ValueError, match="eval.checkpoint"):
        from gesture_lit.workflows.training import select_checkpoint

        select_checkpoint(best, tmp_path, "first")


def test_sample_distances_are_the_validation_and_the_evaluation_formulas():
    """One function for validation (one seed and a second draw) and the evaluation (every seed)."""
    from gesture_lit.eval.evaluate import sample_distances

    rng = np.random.default_rng(0)
    real, first, second, third = (rng.normal(size=(50, 33)) * 10 for _ in range(4))
    one = sample_distances([first], real, second=second)
    assert one["mse"] == float(np.mean((first - real) ** 2))
    assert one["noise_spread"] == float(np.mean(np.abs(first - second)))
    assert one["real_spread"] == float(np.mean(np.abs(real - real.mean(axis=0))))
    several = sample_distances([first, second, third], real)
    assert several["mse"] == pytest.approx(
        np.mean([np.mean((g - real) ** 2) for g in (first, second, third)])
    )
    assert several["noise_spread"] == one["noise_spread"]
    assert sample_distances([first], real)["noise_spread"] == 0.0


def test_reference_scores_are_kept_per_data_and_settings_and_read_back(tmp_path, shared_cache, monkeypatch):
    from conftest import compose_config

    import gesture_lit.eval.evaluate as evaluate
    from gesture_lit.workflows.training import build_datamodule

    datamodule = build_datamodule(
        compose_config(["experiment=tiny", "data.progress=false"], tmp_path, shared_cache)
    )
    computed = []
    original = evaluate.reference_scores

    def counting(*args, **kwargs):
        computed.append(args[2] if len(args) > 2 else kwargs.get("seeds"))
        return original(*args, **kwargs)

    monkeypatch.setattr(evaluate, "reference_scores", counting)
    cache = tmp_path / "references"
    first = evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.5)
    again = evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.5)
    assert len(computed) == 1 and again == first  # read back, not scored again
    assert set(first) == {"true_sampler", "mismatched_real_motion"}
    assert first["mismatched_real_motion"]["kde_mean"] == pytest.approx(
        original(datamodule, "test", [0, 1], 0.5)["mismatched_real_motion"]["kde_mean"]
    )
    # other seeds or another fixed bandwidth are other references
    evaluate.cached_reference_scores(cache, datamodule, "test", [0, 2], 0.5)
    evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.6)
    assert len(computed) == 3 and len(list(cache.glob("*.json"))) == 3
    # an entry that does not read is scored again and rewritten
    entry = cache / f"{evaluate.references_key(datamodule, 'test', [0, 1], 0.5)}.json"
    entry.write_text('{"true_sampler": ')
    assert evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.5) == first
    assert len(computed) == 4 and json.loads(entry.read_text()) == first
    # no cache folder: always scored
    evaluate.cached_reference_scores(None, datamodule, "test", [0, 1], 0.5)
    assert len(computed) == 5


@pytest.mark.slow
@pytest.mark.parametrize("model", ["unrolled_cgan", "baseline", "diffusion"])
def test_tensorboard_counts_iterations_and_the_bar_shows_the_run(model, tmp_path, shared_cache, capsys):
    """Every scalar at its iteration of Algorithm 1 (a validation after iteration i at i), once: no Lightning
    `epoch` scalar, no `_step` / `_epoch` copies; the progress bar counts the run's iterations, not an epoch's,
    and shows the latest dev KDE."""
    from gesture_lit.workflows.curves import read_scalars

    overrides = [
        f"model={model}",
        "experiment=tiny",
        "trainer.max_steps=6",
        "trainer.enable_progress_bar=true",
    ]
    metrics = train(compose_config(overrides, tmp_path, shared_cache))
    scalars = read_scalars(tmp_path)
    tags = {tag for tag in scalars if not tag.startswith("hparam/")}
    assert "epoch" not in tags and not [t for t in tags if t.endswith(("_step", "_epoch"))], sorted(tags)
    assert scalars["val/kde"][0].tolist() == [2, 4, 6]  # val_check_interval 2
    assert scalars["val/kde"][1][-1] == pytest.approx(metrics["dev_last"]["kde"], rel=1e-5)
    train_tags = [t for t in tags if t.startswith("train/")]
    if model == "baseline":  # autoencoder_iterations 2, then the speech encoder
        assert scalars["train/ae_loss"][0].tolist() == [1, 2]
        assert scalars["train/speech_loss"][0].tolist() == [3, 4, 5, 6]
    elif model == "diffusion":  # one value per iteration, the mean of its denoising steps
        assert train_tags == ["train/denoising_loss"]
        assert scalars["train/denoising_loss"][0].tolist() == [1, 2, 3, 4, 5, 6]
    else:
        assert {"train/d_real", "train/d_fake", "train/g_loss"} <= set(train_tags)
        assert all(scalars[t][0].tolist() == [1, 2, 3, 4, 5, 6] for t in train_tags)
        assert metrics["train"]["d_real"] == pytest.approx(np.mean(scalars["train/d_real"][1][-2:]), rel=1e-4)
    bar = capsys.readouterr().out.replace("\r", "\n")
    assert "iteration: 100%" in bar and "6/6" in bar and "dev KDE=" in bar
    assert "Epoch" not in bar


def test_a_references_cache_entry_that_is_not_scores_is_reported_and_scored_again(
    tmp_path, shared_cache, monkeypatch, caplog
):
    """Issue 34, 8: garbage in .cache/references/<key>.json went into metrics.json with status ok (and the
    table then reported the rows as missing)."""
    from conftest import compose_config

    import gesture_lit.eval.evaluate as evaluate
    from gesture_lit.workflows.training import build_datamodule

    datamodule = build_datamodule(
        compose_config(["experiment=tiny", "data.progress=false"], tmp_path, shared_cache)
    )
    cache = tmp_path / "references"
    good = evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.5)
    entry = cache / f"{evaluate.references_key(datamodule, 'test', [0, 1], 0.5)}.json"
    mismatched = good["mismatched_real_motion"]
    computed = []
    monkeypatch.setattr(evaluate, "reference_scores", lambda *a, **k: computed.append(1) or good)
    bad_entries = [
        {"mismatched_real_motion": "garbage"},
        {"mismatched_real_motion": {"kde_mean": "high"}},
        {"mismatched_real_motion": {**mismatched, "kde_mean": float("nan")}},
        {"mismatched_real_motion": {**mismatched, "kde_per_seed": [1.0]}},  # not 2 seeds
        {"mismatched_real_motion": {**mismatched, "split": "dev"}},
        {"mismatched_real_motion": {**mismatched, "kde_fixed_bandwidth": None}},
        {"mismatched_real_motion": mismatched, "true_sampler": 7},
        {"mismatched_real_motion": mismatched, "a row": {}},
        [1, 2],
    ]
    for bad in bad_entries:
        entry.write_text(json.dumps(bad))
        caplog.clear()
        with caplog.at_level("WARNING", logger="gesture_lit.eval.evaluate"):
            assert evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.5) == good, bad
        (line,) = [r.getMessage() for r in caplog.records]
        assert f"references cache: ignoring bad entry {entry}" in line and "scoring again" in line
        assert json.loads(entry.read_text()) == good
    assert len(computed) == len(bad_entries)
    assert (
        evaluate.cached_reference_scores(cache, datamodule, "test", [0, 1], 0.5) == good
    )  # a good one: read
    assert len(computed) == len(bad_entries)


def test_the_data_reaches_the_model_one_way_and_nothing_writes_back_into_the_config(tmp_path, shared_cache):
    """The data module draws the batches the model's Algorithm 1 asks for from the start (no value pushed back
    into it after the model is built), and the joints it chose go into a copy of the config, not into `cfg`."""
    from conftest import compose_config

    from gesture_lit.workflows.training import build_datamodule, build_model, with_chosen_joints

    cfg = compose_config(["experiment=tiny", "data.progress=false"], tmp_path, shared_cache)
    composed = OmegaConf.to_container(cfg)
    datamodule = build_datamodule(cfg)
    model = build_model(cfg, datamodule)
    assert model.hparams.unroll_steps > 0 and model.hparams.unroll_style == "paper"
    assert datamodule.batches_per_iteration == model.batches_per_iteration == model.hparams.unroll_steps + 1
    chosen = with_chosen_joints(cfg, datamodule)
    assert list(chosen.data.joints) == list(datamodule.settings.joints) and len(chosen.data.joints) == 11
    assert OmegaConf.to_container(cfg) == composed  # cfg as composed: nothing written back
    assert composed["data"]["joints"] != list(datamodule.settings.joints)


def test_the_dev_kde_that_picks_the_best_checkpoint_averages_validation_samples_generations(
    tmp_path, shared_cache, monkeypatch
):
    import gesture_lit.models.base as base

    scored, kde = [], base.kde_log_likelihood

    def recording_kde(generated, real, **kwargs):
        score = kde(generated, real, **kwargs)
        scored.append((generated.copy(), float(score.mean)))
        return score

    monkeypatch.setattr(base, "kde_log_likelihood", recording_kde)
    overrides = [
        "model=unrolled_cgan",
        "experiment=tiny",
        "trainer.max_steps=2",
        "model.validation_samples=3",
    ]
    metrics = train(compose_config(overrides, tmp_path, shared_cache))
    assert len(scored) == 3  # one validation (val_check_interval 2), three generations of the dev split
    (first, a), (second, b), (third, c) = scored
    assert not np.allclose(first, second) and not np.allclose(second, third)
    assert metrics["dev_last"]["kde"] == pytest.approx((a + b + c) / 3, rel=1e-5)
