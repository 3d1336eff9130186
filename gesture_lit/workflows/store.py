"""The trained-model store: runs that would train the same weights train them once.

Every run's training signature (`training_signature`: a digest of the config without the keys that only
change how a trained model is evaluated, `EVALUATION_ONLY_KEYS`, plus `TRAINING_CODE_VERSION`; a corpus root
inside `paths.cache_dir` enters relative to it, so clones of the repository share signatures) names an
entry `<paths.log_dir>/trained/<signature>/`: `model.ckpt` (the checkpoint the training run evaluated) and
`done.json` (the facts of that training), written once training has finished; `<signature>.lock` beside it
is held while an entry is looked up or trained, so parallel sweep jobs with one signature train once
(`python train.py -m noise.F=20,30,40` trains once and evaluates three times). A run that reused an entry
records `"checkpoint_source": "reused <entry>"` in its metrics.json (`reused_store_checkpoint` reads it
back); an entry that does not load is set aside and trained again.

Nothing is lost when a training is killed: `training.json` in the entry names the run folder training it,
and the next run with that signature (the same command again, e.g. a sweep rerun after a machine went down)
continues from that folder's `checkpoints/last.ckpt` instead of starting over (`unfinished_training`),
provided the checkpoint's own config has the same signature. Resumed training ends where an uninterrupted
one would (docs/reliability.md).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import time
from collections.abc import Callable
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from gesture_lit.data.skeleton import map_joints
from gesture_lit.infra.atomic import copy_file_atomic, file_lock, write_json_atomic
from gesture_lit.workflows.checkpoint import EVALUATION_MODEL_KEYS, CheckpointError, load_run, read_checkpoint

log = logging.getLogger(__name__)

# Config keys that change how a trained model is evaluated or where things go, not what is trained: runs that
# differ only in these share one trained model (`python train.py -m noise.F=20,30,40` trains once).
EVALUATION_ONLY_KEYS = (
    "paths",
    "hydra",
    "eval",
    "noise",
    "logger",
    "callbacks",
    "ckpt_path",
    "resume",
    "task_name",
    "torch_threads",
    "keep_freed_memory",
    "reuse_trained",
    "report",
    "model.eval_noise",
    "model.F",
    "model.p_repeat",
    "model.guidance_scale",
    "model.sampling_steps",
    "model.figure_every",
    "trainer.enable_progress_bar",
    "trainer.enable_model_summary",
    "trainer.plugins",
    "data.progress",
    "data.num_workers",
    "data.eval_batch_size",
)


# The config's shared settings (conf/train.yaml): each model config takes what it uses by interpolation, so once
# resolved they are in `model`; the sections themselves also hold other models' settings, which must not make a
# model train again (a new baseline setting retrained every GAN).
SHARED_SECTIONS = ("net", "gan", "baseline")

# Part of every training signature: bump it when a change to the training code changes what a given config
# trains (stored models of the old code are then not reused).
TRAINING_CODE_VERSION = 3  # 3: unroll_style=official no longer restores D (issue 14)

# Model keys added after models were stored: key -> (the value that trains exactly what the code trained before
# the key existed, the keys that mean nothing at that value). At that value they leave the signature, so the
# stored models stay valid (a constant learning rate has no schedule length).
MODEL_KEYS_ADDED_LATER = {
    "lr_schedule": ("constant", ("lr_schedule_iterations",)),
    "variety_window": (None, ()),
    "discriminator_velocity": (False, ()),
    "discriminator_windows": ([], ("discriminator_window_weight", "discriminator_window_head")),
    "discriminator_window_head": ("lstm", ()),
    "feature_matching_weight": (0.0, ()),
    "r1_weight": (0.0, ("r1_lazy",)),
    "r1_lazy": (False, ()),
    "mismatched_speech_weight": (0.0, ("mismatched_speech_shift",)),
    "mismatched_speech_shift": (0, ()),
    "speech_context_frames": (1, ()),
    "validation_samples": (1, ()),
    "ema_warmup": (10, ()),
}


def training_signature(cfg: DictConfig) -> str:
    """A digest of everything that determines the trained weights (data, model, training, seed, code version):
    of `signature_settings`."""
    return hashlib.sha256(
        json.dumps(signature_settings(cfg), sort_keys=True, default=str).encode()
    ).hexdigest()[:16]


def signature_settings(cfg: DictConfig) -> dict:
    """The settings of `cfg` that determine the trained weights, resolved: the config without the keys that only
    change how a trained model is evaluated (`EVALUATION_ONLY_KEYS`), plus the code version."""
    tree = OmegaConf.to_container(cfg, resolve=True)
    _corpus_root_within_cache(tree)
    model = tree.get("model") or {}
    # Trained with Algorithm 2's noise, its chunk length F and repeat probability shape the weights.
    trained_with = (
        {k: model.get(k) for k in ("F", "p_repeat")} if model.get("train_noise") == "variating" else {}
    )
    for dotted in EVALUATION_ONLY_KEYS:
        *parents, leaf = dotted.split(".")
        node = tree
        for parent in parents:
            node = node.get(parent, {}) if isinstance(node, dict) else {}
        if isinstance(node, dict):
            node.pop(leaf, None)
    data = tree.get("data", {})
    data.pop("cache_dir", None)  # where features are cached does not change them
    # The skeleton maps choose data.joints (`train` sets it to the chosen names before this runs): the names are
    # what is trained on, however they were chosen, so a default run keeps the signature it had before maps.
    maps = data.get("skeleton_maps") or {}
    if data.get("joints") is None and data.get("skeleton") in maps:
        data["joints"] = list(map_joints(maps[data["skeleton"]]))
    if data.get("joints") is not None:
        data.pop("skeleton", None)
        data.pop("skeleton_maps", None)
    if data.get("segment", "none") == "none":  # files not cut: the cutting settings change nothing
        for key in [k for k in data if k.startswith("segment")]:
            data.pop(key)
    # at its neutral value a key added later trains what came before it
    for key, (neutral, meaningless) in MODEL_KEYS_ADDED_LATER.items():
        if model.get(key) == neutral:
            for unused in (key, *meaningless):
                model.pop(unused, None)
    for section in SHARED_SECTIONS:  # resolved into the model's own keys above; the rest is other models'
        tree.pop(section, None)
    if trained_with:
        tree["training_noise"] = trained_with
    tree["training_code_version"] = TRAINING_CODE_VERSION
    tree["evaluated_checkpoint"] = cfg.get("eval", {}).get("checkpoint", "last")  # what the store keeps
    return tree


# How a corpus root inside paths.cache_dir enters a signature: relative to it, after this marker.
CACHE_DIR_MARKER = "<paths.cache_dir>"


def _corpus_root_within_cache(tree: dict) -> None:
    """Write data.corpus.root relative to paths.cache_dir where it lies inside it (the embedded corpus, generated
    there from its own settings): the same corpus trains the same model in any clone of the repository, while
    two real corpora in different folders stay two signatures."""
    corpus = (tree.get("data") or {}).get("corpus")
    cache_dir = (tree.get("paths") or {}).get("cache_dir")
    if (
        not isinstance(corpus, dict)
        or not isinstance(corpus.get("root"), str)
        or not isinstance(cache_dir, str)
    ):
        return
    root, cache = Path(corpus["root"]).resolve(), Path(cache_dir).resolve()
    if root.is_relative_to(cache):
        corpus["root"] = f"{CACHE_DIR_MARKER}/{root.relative_to(cache).as_posix()}"


# metrics.json's "checkpoint_source" of a run that reused a stored model: this prefix, then the store entry,
# whose model.ckpt is the checkpoint the run evaluated.
REUSED_PREFIX = "reused "


def reused_store_checkpoint(metrics: dict) -> Path | None:
    """The store's model.ckpt that a run reused (from its metrics.json dict); None for a run that trained."""
    source = metrics.get("checkpoint_source") if isinstance(metrics, dict) else None
    if not isinstance(source, str) or not source.startswith(REUSED_PREFIX):
        return None
    return Path(source[len(REUSED_PREFIX) :]) / "model.ckpt"


def store_entry(cfg: DictConfig) -> Path:
    """The store's folder for this run's training signature."""
    return Path(cfg.paths.log_dir) / "trained" / training_signature(cfg)


def reuse_allowed(cfg: DictConfig) -> bool:
    """Whether this run may use the store: `reuse_trained` is on, and it neither resumes a checkpoint
    (`ckpt_path`, `resume`) nor trains data-parallel (a ddp strategy)."""
    strategy = str(cfg.trainer.get("strategy", ""))
    resuming = cfg.get("ckpt_path") is not None or cfg.get("resume") is not None
    return bool(cfg.get("reuse_trained", True)) and "ddp" not in strategy and not resuming


def load_trained(cfg: DictConfig, checkpoint: Path):
    """A stored model with this run's evaluation settings (noise kind, chunk length F) applied."""
    settings = {k: cfg.model[k] for k in EVALUATION_MODEL_KEYS if k in cfg.model}
    return load_run(checkpoint, target=cfg.model._target_, **settings).model


def set_aside(store: Path) -> Path | None:
    """Move a store entry that does not load out of the way: model.ckpt becomes model.ckpt.corrupt-<time>
    (kept for inspection) and done.json goes, so the entry is trained again. Returns the new name (None
    where there was no model.ckpt)."""
    aside = store / f"model.ckpt.corrupt-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    moved = (store / "model.ckpt").exists()
    if moved:
        os.replace(store / "model.ckpt", aside)
    (store / "done.json").unlink(missing_ok=True)
    return aside if moved else None


def unfinished_training(store: Path) -> Path | None:
    """The last.ckpt of a killed training of this store entry's signature, to continue (None if there is none).

    The entry's training.json names the run folder that trained it last; its checkpoint counts only if it
    loads and its stored config has the entry's signature (the folder may since hold another run)."""
    try:
        run = Path(json.loads((store / "training.json").read_text())["run"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    # also when `run` is this run's own folder: a sweep run again writes into the same job folders
    last = run / "checkpoints" / "last.ckpt"
    if not last.is_file():
        return None
    try:
        config = read_checkpoint(last).get("config")
        signature = training_signature(OmegaConf.create(config)) if isinstance(config, dict) else None
    except (CheckpointError, ValueError) as error:
        log.warning("trained-model store: the unfinished training's %s; training from the start", error)
        return None
    if signature != store.name:
        log.warning("trained-model store: %s holds another training now; training from the start", last)
        return None
    return last


def fit_or_reuse(cfg: DictConfig, output_dir: Path, fit: Callable[[Path | None], tuple]):
    """Train with `fit`, or load the model an earlier run trained with the same signature (`reuse_trained`).

    fit: trains this run and returns (model, trainer, facts), having written the checkpoint
        `output_dir/checkpoints/<facts["evaluated_checkpoint"]["file"]>`, which the store keeps. Its argument
        is the checkpoint of a killed training of the same signature to continue from, or None.
    Returns (model, trainer or None, facts); the facts say where the weights came from.
    """
    if not reuse_allowed(cfg):
        model, trainer, facts = fit(None)
        return model, trainer, {**facts, "checkpoint_source": "trained"}
    store = store_entry(cfg)
    with file_lock(store.with_suffix(".lock")):
        done = store / "done.json"
        if done.is_file():
            try:
                facts = json.loads(done.read_text())
                model = load_trained(cfg, store / "model.ckpt")
            except (CheckpointError, ValueError, OSError) as error:
                aside = set_aside(store)
                where = f"moved aside to {aside.name}" if aside else "entry cleared"
                log.warning("trained-model store: %s; %s, training again", error, where)
            else:
                log.info("reusing the model trained in %s (same training settings)", facts["trained_in"])
                return model, None, {**facts, "checkpoint_source": f"{REUSED_PREFIX}{store}"}
        resume_from = unfinished_training(store)
        if resume_from is not None:
            log.info("trained-model store: continuing the killed training in %s", resume_from.parents[1])
        store.mkdir(parents=True, exist_ok=True)
        write_json_atomic(store / "training.json", {"run": str(output_dir)})
        model, trainer, facts = fit(resume_from)
        copy_file_atomic(
            output_dir / "checkpoints" / facts["evaluated_checkpoint"]["file"], store / "model.ckpt"
        )
        write_json_atomic(done, facts)
        (store / "training.json").unlink(missing_ok=True)  # finished: nothing to continue
    return model, trainer, {**facts, "checkpoint_source": "trained"}
