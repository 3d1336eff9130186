"""What `train.py` does with a composed config: build, seed, fit, evaluate, write `metrics.json`.

A run whose training an earlier run already did reuses that run's model (`gesture_lit.workflows.store`).

Objects are built from the config with `hydra.utils.instantiate` here, at the edge; library code below
takes plain arguments. Iteration budgets in the config (`trainer.max_steps`) are Algorithm-1 iterations and
are converted to optimizer steps for Lightning.
"""

from __future__ import annotations

import functools
import logging
import math
import time
import traceback
from pathlib import Path

import lightning as L
import numpy as np
import torch
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from gesture_lit.data.skeleton import links
from gesture_lit.eval.evaluate import (
    cached_reference_scores,
    evaluate_model,
    ground_truth_kde,
    prepare_gesture_metrics,
    reference_bandwidth,
    speed_histogram_figures,
)
from gesture_lit.infra.atomic import atomic_open, remove_stale_temporaries, write_json_atomic
from gesture_lit.infra.checks import check_integer
from gesture_lit.infra.memory import keep_freed_memory
from gesture_lit.infra.progress import IterationProgressBar
from gesture_lit.models.base import TrainingDiverged
from gesture_lit.workflows.checkpoint import carry_checkpoints, read_checkpoint
from gesture_lit.workflows.render import frame_strip
from gesture_lit.workflows.report import write_report
from gesture_lit.workflows.store import fit_or_reuse, signature_settings
from gesture_lit.workflows.table import RUN_FILE, scored_split

log = logging.getLogger(__name__)


def record_failure(output_dir: Path, error: BaseException) -> None:
    """metrics.json for a job that crashed: status failed, the error, and its traceback in error.txt
    (a metrics.json that already records this failure, with more detail, is kept); where even these cannot be
    written (a full disk), a log line says so."""
    try:
        output_dir.mkdir(parents=True, exist_ok=True)
        (output_dir / "error.txt").write_text("".join(traceback.format_exception(error)))
        if isinstance(error, TrainingDiverged) and (output_dir / "metrics.json").is_file():
            return
        write_json_atomic(
            output_dir / "metrics.json",
            {"status": "failed", "error": f"{type(error).__name__}: {error}", "problems": [str(error)]},
        )
    except OSError as write_error:  # the disk that stopped the run may take no more
        log.error("cannot mark the run failed in %s: %s", output_dir, write_error)


def build_datamodule(cfg: DictConfig):
    """The data module of `cfg.data`, prepared and set up. An iteration draws as many training batches as the
    model of `cfg.model` asks for (`GestureModule.batches_per_iteration_of`)."""
    # One epoch per dev evaluation unless set: checkpoints are then written at epoch ends, where a resumed run
    # picks up exactly (a new epoch, its batches seeded by the epoch number).
    iterations_per_epoch = cfg.data.get("iterations_per_epoch") or int(cfg.trainer.val_check_interval)
    batches_per_iteration = get_class(cfg.model._target_).batches_per_iteration_of(cfg.model)
    datamodule = instantiate(
        cfg.data, iterations_per_epoch=iterations_per_epoch, batches_per_iteration=batches_per_iteration
    )
    datamodule.prepare_data()
    datamodule.setup()
    return datamodule


def with_chosen_joints(cfg: DictConfig, datamodule) -> DictConfig:
    """A copy of `cfg` whose `data.joints` names the BVH nodes the data module chose (`data.joints`, or
    `data.skeleton`'s map): the config the checkpoint stores, so the trained-model signature and generate.py
    see the names trained on. `cfg` itself stays as composed."""
    return OmegaConf.merge(cfg, {"data": {"joints": list(datamodule.settings.joints)}})


def scored_split_name(cfg: DictConfig) -> str:
    """The split a run is scored on, `eval.split`: test (what Table 1 reports) or dev (what settings are tuned
    on); metrics.json keeps its scores under that name and says which in "split"."""
    split = cfg.eval.get("split", "test")
    if split not in ("test", "dev"):
        raise ValueError(f"eval.split must be test or dev, got {split!r}")
    return str(split)


def build_model(cfg: DictConfig, datamodule):
    """The model of `cfg.model`, with what its class takes from the data (`GestureModule.data_arguments`:
    sizes, statistics)."""
    from_data = get_class(cfg.model._target_).data_arguments(cfg.model, datamodule)
    # _convert_="all": the arguments arrive as plain dicts and lists (no DictConfig), which is what lets the
    # saved hyper-parameters load with weights_only=True.
    return instantiate(cfg.model, _convert_="all", **from_data)


class ConfigInCheckpoint(L.Callback):
    """Stores the run's full resolved config in every checkpoint (key "config"), beside the scalers that
    the data module's `state_dict` contributes, so a checkpoint alone can rebuild its model and features."""

    def __init__(self, config: dict):
        self.config = config

    def on_save_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        checkpoint["config"] = self.config


def build_loggers(cfg: DictConfig) -> list:
    """The run's loggers (conf/logger/), e.g. its TensorBoard writer under <run folder>/tb."""
    return [instantiate(c) for c in (cfg.get("logger") or {}).values() if c is not None]


class NoAdvertising(logging.Filter):
    """Drops Lightning's tips for its paid services ("💡 Tip: For seamless cloud uploads ..."), which it
    logs on every run."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith("💡 Tip:")


def quiet_lightning_tips() -> None:
    """Install `NoAdvertising` (once) on the loggers Lightning's rank-zero messages go to."""
    for name in ("lightning.pytorch.utilities.rank_zero", "lightning.fabric.utilities.rank_zero"):
        lightning_log = logging.getLogger(name)
        if not any(isinstance(f, NoAdvertising) for f in lightning_log.filters):
            lightning_log.addFilter(NoAdvertising())


def build_trainer(cfg: DictConfig, model, output_dir: Path) -> L.Trainer:
    quiet_lightning_tips()
    callbacks = [instantiate(c) for c in (cfg.get("callbacks") or {}).values() if c is not None]
    callbacks.append(ConfigInCheckpoint(OmegaConf.to_container(cfg, resolve=True)))
    loggers = build_loggers(cfg)
    iterations = int(cfg.trainer.max_steps)
    if iterations < 1:
        raise ValueError(f"trainer.max_steps must be >= 1 iteration, got {iterations}")
    if cfg.trainer.get("enable_progress_bar", True):
        callbacks.append(IterationProgressBar(iterations))  # iterations of the run, not of an epoch
    return instantiate(
        cfg.trainer,
        max_steps=iterations * model.steps_per_iteration,
        val_check_interval=min(int(cfg.trainer.val_check_interval), iterations),
        callbacks=callbacks,
        logger=loggers or False,
        default_root_dir=str(output_dir),
    )


def diagnose(metrics: dict, train_stats: dict, is_generative: bool, collapse_fraction: float) -> list[str]:
    """Reasons a GAN run is a failed run rather than a result (empty when it is fine)."""
    problems = []
    if not is_generative:
        return problems
    test = scored_split(metrics)
    if test["noise_spread"] < collapse_fraction * test["real_spread"]:
        problems.append(
            f"mode collapse: samples with different noise differ by {test['noise_spread']:.4g} per value, "
            f"under {collapse_fraction:g} x the real data's spread ({test['real_spread']:.4g}): G ignores z"
        )
    d_real, d_fake = train_stats.get("d_real"), train_stats.get("d_fake")
    if d_real is not None and d_fake is not None and d_real > 0.95 and d_fake < 0.05:
        problems.append(
            f"the discriminator wins outright: D(x) = {d_real:.3f}, D(G(z)) = {d_fake:.3f} at the end of training"
        )
    return problems


def final_train_stats(trainer: L.Trainer) -> dict:
    """Means over the last epoch of the per-iteration training scalars (D(x), D(G(z)), losses)."""
    stats = {}
    for key, value in trainer.callback_metrics.items():
        if key.startswith("train/") and key.endswith("_epoch"):
            stats[key[len("train/") : -len("_epoch")]] = float(value)
    return stats


def table_row(cfg: DictConfig) -> str:
    """The Table 1 row a run scores, named by its model class (`GestureModule.table_row`) from the arguments it
    is built with (`cfg.model`): known before any data work (`RUN_FILE`)."""
    return get_class(cfg.model._target_).table_row(cfg.model)


class ResumeError(ValueError):
    """`resume=` / `ckpt_path=` would continue a training with other settings; the message names the keys."""


# Training settings (`signature_settings`) that a resumed training may change: how many iterations it runs (more
# than the checkpoint's run was given, `check_resumed_settings`), and which checkpoint the run then evaluates.
RESUMABLE_KEYS = ("trainer.max_steps", "evaluated_checkpoint")


def check_resumed_settings(cfg: DictConfig, path: Path, stored: object) -> None:
    """ResumeError unless `cfg` trains what the checkpoint at `path` (its stored config `stored`) was
    training: the same training settings, and at least the iterations it was given (more continue it)."""
    if not isinstance(stored, dict):
        raise ResumeError(f"resume: {path} stores no config (not a gesture-lit training checkpoint)")
    before = _flatten(signature_settings(OmegaConf.create(stored)))
    now = _flatten(signature_settings(cfg))
    changed = [
        k
        for k in sorted(before.keys() | now.keys())
        if k not in RESUMABLE_KEYS and before.get(k) != now.get(k)
    ]
    if changed:
        shown = ", ".join(f"{k} {_short(before.get(k))} -> {_short(now.get(k))}" for k in changed[:8])
        more = f" and {len(changed) - 8} more" if len(changed) > 8 else ""
        raise ResumeError(
            f"resume: {path} was trained with other settings ({shown}{more}): give the run's own settings; "
            "only trainer.max_steps may grow"
        )
    given, planned = int(cfg.trainer.max_steps), before.get("trainer.max_steps")
    if isinstance(planned, int) and given < planned:
        raise ResumeError(
            f"resume: {path} was trained toward trainer.max_steps={planned}: a continued training may only run "
            f"more iterations, got trainer.max_steps={given}"
        )


def _short(value: object, width: int = 40) -> str:
    text = "(absent)" if value is None else repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def remove_leftovers(*folders: Path) -> None:
    """Remove the temporaries that killed writers left in `folders` (`remove_stale_temporaries`), logged."""
    for folder in folders:
        for path in remove_stale_temporaries(folder):
            log.warning("removed %s, the temporary of a killed run", path)


def resume_checkpoint(cfg: DictConfig) -> str | None:
    """The checkpoint to continue from: `ckpt_path`, or `resume=<run folder>`'s checkpoints/last.ckpt, checked
    (`check_resumed_settings`); the temporaries a kill left beside it are removed."""
    if cfg.get("ckpt_path"):
        path = Path(cfg.ckpt_path)
    elif cfg.get("resume"):
        path = Path(cfg.resume) / "checkpoints" / "last.ckpt"
    else:
        return None
    if not path.is_file():
        raise FileNotFoundError(f"resume: no checkpoint at {path}")
    # a truncated or foreign file: CheckpointError naming it, before anything runs
    check_resumed_settings(cfg, path, read_checkpoint(path).get("config"))
    remove_leftovers(path.parent)
    return str(path)


def fit(cfg: DictConfig, datamodule, output_dir: Path, gesture_metrics=None, resume_from=None):
    """Train the configured model; returns (model, trainer, facts about the training). A prepared
    `gesture_metrics` (`gesture_lit.eval.standard.GestureMetrics`) is also logged at each dev validation.

    The training continues `resume_from` when given (a checked checkpoint: `resume=` / `ckpt_path=`'s, or the
    trained-model store's unfinished training of this signature). Its checkpoints (last and best) are first
    carried into this run's folder (`carry_checkpoints`), so the best dev checkpoint of the whole training is
    the one evaluated.

    On divergence (a non-finite loss) `divergence.on_nan=stop` ends the run failed; `rollback` restarts from
    the last good checkpoint with the learning rates times `divergence.lr_factor`, at most
    `divergence.max_rollbacks` times.
    """
    started = time.time()
    policy = cfg.get("divergence") or {}
    lr_factor = float(policy.get("lr_factor", 0.5))
    rollbacks: list[str] = []
    ckpt_path = str(carry_checkpoints(resume_from, output_dir / "checkpoints")) if resume_from else None
    if resume_from:
        log.info("continuing the training of %s", resume_from)
    last_good = output_dir / "checkpoints" / "last.ckpt"
    while True:
        model = build_model(cfg, datamodule)
        model.lr_scale = lr_factor ** len(rollbacks)
        model.gesture_metrics = gesture_metrics
        trainer = build_trainer(cfg, model, output_dir)
        try:
            trainer.fit(model, datamodule=datamodule, ckpt_path=ckpt_path)
            break
        except TrainingDiverged as error:
            can_roll_back = (
                policy.get("on_nan", "stop") == "rollback"
                and len(rollbacks) < int(policy.get("max_rollbacks", 3))
                and last_good.is_file()
            )
            if can_roll_back:
                rollbacks.append(str(error))
                log.warning(
                    "%s; rolling back to %s with learning rates x %s",
                    error,
                    last_good,
                    lr_factor ** len(rollbacks),
                )
                ckpt_path = str(last_good)
                continue
            write_json_atomic(
                output_dir / "metrics.json",
                {
                    "status": "failed",
                    "error": str(error),
                    "problems": [str(error)],
                    "rollbacks": rollbacks,
                    "last_good_checkpoint": str(last_good) if last_good.is_file() else None,
                },
            )
            raise
    trainer.save_checkpoint(output_dir / "checkpoints" / "last.ckpt")
    iterations = model.iteration
    evaluated = select_checkpoint(model, output_dir, cfg.eval.get("checkpoint", "last"))
    facts = {
        "iterations": iterations,
        "evaluated_checkpoint": evaluated,
        "fit_seconds": round(time.time() - started, 1),
        "train": final_train_stats(trainer),
        "dev_last": {
            k[len("val/") :]: float(v) for k, v in trainer.callback_metrics.items() if k.startswith("val/")
        },
        "trained_in": str(output_dir),
        "resumed_from": str(resume_from) if resume_from else None,
        "rollbacks": rollbacks,
    }
    return model, trainer, facts


def select_checkpoint(model, output_dir: Path, which: str) -> dict:
    """Load the weights that the run evaluates into `model`: "last" (the paper: the last iteration's) or
    "best" (the checkpoint with the best dev KDE, `checkpoints/best.ckpt`: model selection on dev). Returns
    {"file", "iteration"} of the checkpoint used."""
    if which not in ("last", "best"):
        raise ValueError(f"eval.checkpoint must be last or best, got {which!r}")
    path = output_dir / "checkpoints" / "best.ckpt"
    if which == "last" or not path.is_file():
        return {"file": "last.ckpt", "iteration": model.iteration}
    state = read_checkpoint(path)
    model.load_state_dict(state["state_dict"])
    return {"file": "best.ckpt", "iteration": int(state["global_step"]) // model.steps_per_iteration}


# key -> (lowest value or None, whether null is allowed): integers checked before any feature extraction or
# training (an absent key is not checked).
INTEGER_KEYS = {
    "seed": (None, False),
    "trainer.max_steps": (1, False),
    "trainer.val_check_interval": (1, False),
    "torch_threads": (1, True),
    "data.batch_size": (1, False),
    "net.embed_dim": (1, False),
    "net.hidden_size": (1, False),
    "net.num_layers": (1, False),  # 0 layers would train a per-frame network, not the paper's LSTMs
    "baseline.max_train_frames": (1, True),  # null: every frame
    "divergence.max_rollbacks": (0, False),
}
# key -> (lowest value, whether the lowest is allowed, highest value or None): numbers that must be finite and
# in range (a null value skips the check), checked before any feature extraction or training.
RANGE_KEYS = {
    "noise.F": (1, True, None),
    "noise.p_repeat": (0.0, True, 1.0),
    "gan.lr": (0.0, False, None),
    "gan.gradient_clip": (0.0, False, None),
    "gan.mode_seeking_weight": (0.0, True, None),
    "gan.variety_weight": (0.0, True, None),
    "gan.variety_samples": (1, True, None),
    "gan.unroll_steps": (0, True, None),
    "model.lr_generator": (0.0, False, None),
    "model.lr_discriminator": (0.0, False, None),
    "data.align_tolerance_s": (0.0, True, None),
    "divergence.lr_factor": (0.0, False, 1.0),
    "eval.collapse_fraction": (0.0, True, 1.0),
}
# key -> the values it may take.
CHOICE_KEYS = {"divergence.on_nan": ("stop", "rollback")}


def check_config(cfg: DictConfig) -> None:
    """Fail at once, naming the key, on values that would otherwise fail late (after feature extraction) or
    train something else than asked."""
    scored_split_name(cfg)
    for key, (minimum, nullable) in INTEGER_KEYS.items():
        if OmegaConf.select(cfg, key, default="absent") == "absent":
            continue
        value = OmegaConf.select(cfg, key)
        if value is not None or not nullable:
            check_integer(value, key, minimum)
    for key, (low, low_allowed, high) in RANGE_KEYS.items():
        value = OmegaConf.select(cfg, key)
        if value is None:
            continue
        number = value if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan
        if not (math.isfinite(number) and (number > low or (low_allowed and number == low))) or (
            high is not None and number > high
        ):
            bound = f"{'>=' if low_allowed else '>'} {low}" + (f" and <= {high}" if high is not None else "")
            raise ValueError(f"{key} must be a finite number {bound}, got {value!r}")
    for key in ("gan.betas", "model.betas"):  # Adam's (beta1, beta2); the model's come from gan's
        betas = OmegaConf.select(cfg, key)
        if betas is None:
            continue
        pair = list(betas) if OmegaConf.is_list(betas) else []
        if len(pair) != 2 or not all(_is_number(b) and 0.0 <= b < 1.0 for b in pair):
            raise ValueError(f"{key} must be two numbers >= 0 and < 1 (Adam's betas), got {betas!r}")
    for key, choices in CHOICE_KEYS.items():
        value = OmegaConf.select(cfg, key, default=choices[0])
        if value not in choices:
            raise ValueError(f"{key} must be one of {', '.join(choices)}, got {value!r}")
    check_noise(cfg)


def check_noise(cfg: DictConfig) -> None:
    """Fail where the noise settings cannot act as written: Algorithm 2's chunk length or repeat probability
    given with one noise vector per sequence (noise=repeat), or a model whose generation noise (the proposed
    model's variating noise) contradicts the noise= option."""
    kind = OmegaConf.select(cfg, "noise.kind")
    if kind == "repeat":
        for key in ("F", "p_repeat"):
            value = OmegaConf.select(cfg, f"noise.{key}")
            if value is not None:
                raise ValueError(
                    f"noise.{key}={value} cannot act with noise=repeat (one noise vector per sequence); "
                    f"Algorithm 2's chunks need noise=variating (the default, model=proposed)"
                )
    eval_noise = OmegaConf.select(cfg, "model.eval_noise")
    if kind is not None and eval_noise is not None and eval_noise != kind:
        raise ValueError(
            f"model.eval_noise={eval_noise} contradicts noise={kind}: model=proposed generates with variating "
            f"noise; one noise vector per sequence is model=unrolled_cgan noise=repeat"
        )


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_accelerator(cfg: DictConfig) -> None:
    """Fail at once, before any data work, where the trainer asks for a GPU that torch cannot use."""
    accelerator = str(cfg.trainer.get("accelerator", "cpu"))
    if accelerator in ("gpu", "cuda") and not torch.cuda.is_available():
        raise ValueError(
            f"trainer.accelerator={accelerator} (trainer=gpu): torch finds no GPU on this machine; use trainer=cpu"
        )


def train(cfg: DictConfig) -> dict:
    """Fit (or reuse) the configured model, evaluate it on the test split and write `metrics.json`."""
    check_config(cfg)
    check_accelerator(cfg)
    resume = resume_checkpoint(cfg)  # a missing or broken resume= / ckpt_path= fails here, before any data
    output_dir = Path(cfg.paths.output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    remove_leftovers(output_dir, output_dir / "checkpoints")  # a sweep run again: its killed job's folder
    # The row and seed, before any data work: a job killed before its metrics.json keeps its row in Table 1.
    write_json_atomic(output_dir / RUN_FILE, {"row": table_row(cfg), "seed": cfg.seed})
    if cfg.get("torch_threads") is not None:
        torch.set_num_threads(int(cfg.torch_threads))
    if cfg.get("keep_freed_memory") and not keep_freed_memory():
        log.info("keep_freed_memory: the C library has no mallopt (not glibc); memory is handled as usual")
    L.seed_everything(cfg.seed, workers=True)
    started = time.time()

    datamodule = build_datamodule(cfg)
    cfg = with_chosen_joints(cfg, datamodule)
    log.info("data: %s", datamodule.summary())
    if datamodule.segments:  # data.segment: where each take was cut
        write_json_atomic(output_dir / "segments.json", datamodule.segments)
    # The field's standard metrics (FGD, beat consistency, L1 diversity, CCA): the FGD extractor is trained
    # once per corpus and settings, then read from its cache (conf/train.yaml eval.gesture_metrics).
    gesture_metrics = prepare_gesture_metrics(
        instantiate(cfg.eval.gesture_metrics) if cfg.eval.get("gesture_metrics") else None, datamodule
    )
    model, trainer, facts = fit_or_reuse(
        cfg,
        output_dir,
        lambda unfinished: fit(cfg, datamodule, output_dir, gesture_metrics, unfinished or resume),
    )
    if trainer is not None and not trainer.is_global_zero:  # data-parallel: one process evaluates and writes
        return {}

    seeds = list(cfg.eval.seeds)
    split = scored_split_name(cfg)
    bandwidth = reference_bandwidth(datamodule, split, seeds)  # every row is also scored at this one
    metrics = {
        "status": "ok",
        "problems": [],
        "row": table_row(cfg),
        "model": cfg.model._target_.rsplit(".", 1)[-1],
        "seed": int(cfg.seed),
        "split": split,
        **facts,
        split: evaluate_model(model, datamodule, split, seeds, bandwidth, gesture_metrics),
        "ground_truth": ground_truth_kde(datamodule, split, bandwidth, gesture_metrics),
        "references": cached_reference_scores(
            cfg.eval.get("references_cache"), datamodule, split, seeds, bandwidth, gesture_metrics
        )
        if cfg.eval.get("references")
        else {},
        "checkpoints": sorted(str(p) for p in (output_dir / "checkpoints").glob("*.ckpt")),
    }
    if gesture_metrics is not None and gesture_metrics.ready:
        metrics["fgd_extractor"] = gesture_metrics.extractor_facts()
    samples, real = metrics[split].pop("_samples"), metrics[split].pop("_real")
    first_seed_samples = samples[next(iter(samples))]
    figures = speed_histogram_figures(first_seed_samples, real, datamodule, metrics["row"])
    # A run that reused a trained model has no trainer: it gets loggers of its own, so that every run of a
    # sweep (python train.py -m noise.F=20,30) shows in TensorBoard beside the others.
    loggers = trainer.loggers if trainer is not None else build_loggers(cfg)
    save_figures(figures, output_dir / "figures", loggers)
    log_clip(samples, real, datamodule, loggers, metrics["row"], output_dir / "figures")
    metrics["figures"] = sorted(str(p) for p in (output_dir / "figures").glob("*.png"))
    metrics["problems"] = diagnose(metrics, metrics["train"], model.is_generative, cfg.eval.collapse_fraction)
    if metrics["problems"]:
        metrics["status"] = "failed"
    metrics["total_seconds"] = round(time.time() - started, 1)
    write_json_atomic(output_dir / "metrics.json", metrics)

    log_hyperparameters(loggers, cfg, metrics)
    if getattr(trainer, "global_rank", 0) == 0:  # one page per run, not one per data-parallel process
        write_run_report(cfg, output_dir, loggers)
    _report(metrics, output_dir)
    return metrics


def write_run_report(cfg: DictConfig, output_dir: Path, loggers: list) -> None:
    """The run's report.html (`gesture_lit.workflows.report`, with the settings of `report`; null: none). One that
    cannot be written is logged and never costs the run its metrics."""
    settings = cfg.get("report")
    if not settings:
        return
    for logger in loggers:  # the learning curve reads the event files
        experiment = getattr(logger, "experiment", None)
        if hasattr(experiment, "flush"):
            experiment.flush()

    try:
        path = write_report(output_dir, **OmegaConf.to_container(settings, resolve=True))
    except Exception as error:  # a report is never worth a run
        log.warning("report.html not written: %s", " ".join(f"{type(error).__name__}: {error}".split()))
    else:
        log.info("report: %s", path)


def final_metrics(metrics: dict) -> dict:
    """The run's headline numbers for TensorBoard's HParams tab (tag -> float): test KDE (mean, standard
    error), the ground truth's, noise and real spread (scaled units), bone-length error (cm), the speed
    histograms' Hellinger distance, the mode coverage gap, FGD, beat consistency and the timing score; the ones a run lacks are left out."""
    test = scored_split(metrics)
    motion = test.get("motion", {})
    values = {
        "hparam/test_kde": test.get("kde_mean"),
        "hparam/test_kde_se": test.get("kde_se"),
        "hparam/ground_truth_kde": metrics.get("ground_truth", {}).get("kde_mean"),
        "hparam/noise_spread": test.get("noise_spread"),
        "hparam/real_spread": test.get("real_spread"),
        "hparam/bone_length_error": (test.get("bone_length_error") or {}).get("mean"),
        "hparam/hellinger_all": (motion.get("hellinger") or {}).get("all"),
        "hparam/mode_tv": motion.get("mode_tv"),
        "hparam/fgd": (test.get("gesture_metrics") or {}).get("fgd"),
        "hparam/bc": (test.get("gesture_metrics") or {}).get("bc"),
        "hparam/timing": (test.get("gesture_metrics") or {}).get("timing"),
    }
    return {k: float(v) for k, v in values.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def log_hyperparameters(loggers: list, cfg: DictConfig, metrics: dict) -> None:
    """The run's resolved settings (flattened, without paths and Hydra's own) with its final metrics, so
    TensorBoard's HParams tab compares runs side by side; then each logger is closed."""
    flat = OmegaConf.to_container(cfg, resolve=True)
    hparams = {k: v for k, v in _flatten(flat).items() if not k.startswith(("paths", "hydra"))}
    for logger in loggers:
        logger.log_hyperparams(hparams, final_metrics(metrics))
        # Flush and close: the test figures and the frame strip were added after training ended, and an
        # event writer left open may drop what it still buffers when the process exits.
        logger.finalize("success")


def save_figures(figures: dict, folder: Path, loggers: list) -> None:
    """Each figure as folder/speed_<name>.png, and into the run's TensorBoard loggers."""
    folder.mkdir(parents=True, exist_ok=True)
    experiments = [getattr(lg, "experiment", None) for lg in loggers]
    for name, figure in figures.items():
        figure.savefig(folder / f"speed_{name}.png", dpi=90)
        for experiment in experiments:
            if hasattr(experiment, "add_figure"):
                experiment.add_figure(f"test/speed_{name}", figure, global_step=0, close=False)


def log_clip(samples: dict, real: list, datamodule, loggers: list, label: str, folder: Path) -> None:
    """Frames of the first test utterance, real above two generations (the first two seeds), as
    folder/generated_vs_real.png and a TensorBoard image. Figures never cost a run its results: a failure
    to draw is logged and the run goes on."""
    from matplotlib.image import imsave

    try:
        fps, joints = datamodule.settings.fps, list(datamodule.settings.joints)
        bones = links(datamodule.parents)  # from the skeleton's hierarchy, whatever the joints are named
        draw = functools.partial(frame_strip, n_frames=8, fps=fps, joint_names=joints, bones=bones)
        strips = [draw(real[0], title="real")]
        strips += [draw(samples[seed][0], title=f"{label}, seed {seed}") for seed in list(samples)[:2]]
        image = np.concatenate(strips, axis=0)
        with atomic_open(folder / "generated_vs_real.png", "wb") as handle:
            imsave(handle, np.ascontiguousarray(image), format="png")
    except (ValueError, OSError) as error:
        log.warning("no frame strip for this run: %s", error)
        return
    for logger in loggers:
        experiment = getattr(logger, "experiment", None)
        if hasattr(experiment, "add_image"):
            experiment.add_image("test/generated_vs_real", image, global_step=0, dataformats="HWC")


def _flatten(tree: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, name + "."))
        else:
            flat[name] = value if isinstance(value, (int, float, str, bool)) else str(value)
    return flat


def _report(metrics: dict, output_dir: Path) -> None:
    test = scored_split(metrics)
    lines = [
        f"run folder: {output_dir}",
        f"  metrics:      {output_dir / 'metrics.json'}",
        f"  checkpoints:  {output_dir / 'checkpoints'}",
        f"  tensorboard:  tensorboard --logdir {output_dir}",
        f"test KDE log-likelihood {test['kde_mean']:.2f} +- {test['kde_se']:.2f} "
        f"(ground truth {metrics['ground_truth']['kde_mean']:.2f}); noise spread {test['noise_spread']:.3g} "
        f"(real spread {test['real_spread']:.3g})",
    ]
    train = metrics["train"]
    if "d_real" in train:
        lines.append(f"end of training: D(x) = {train['d_real']:.3f}, D(G(z)) = {train['d_fake']:.3f}")
    if metrics["problems"]:
        lines += ["FAILED RUN:"] + [f"  - {p}" for p in metrics["problems"]]
    for line in lines:
        log.info(line)
