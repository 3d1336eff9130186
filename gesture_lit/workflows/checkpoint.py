"""Loading a gesture-lit checkpoint: a checkpoint is data, and loading one runs no code from it.

- The file is read with `torch.load(weights_only=True)`: tensors and plain values only, no pickled objects.
- The model class is looked up in `MODEL_CLASSES`, an allow-list of this package's model classes, by the
  name the run's config stored (`model._target_`), and built from the stored hyper-parameters (plain values)
  and weights; nothing named in the checkpoint is imported or instantiated.
- What generation needs besides the weights travels in the checkpoint as plain values: the scalers, the
  feature settings (the stored config's `data` entries) and the BVH skeleton for the export
  (`GestureDataModule.state_dict`, see `gesture_lit.data.skeleton.skeleton_to_data`).

Hyper-parameters a checkpoint stores under an old name are read under today's (`RENAMED_HYPER_PARAMETERS`).

`load_run` is the one loader of a trained run (used by `train.py`'s trained-model store and by
`generate.py`): the model with a run's evaluation settings applied, and what generation needs beside it.
A new model class is in `MODEL_CLASSES` by being defined (`gesture_lit.models.base`).

`write_generation_checkpoint` writes the part of a training checkpoint that generation needs (no
discriminator, no optimizer states): the shipped model (`gesture_lit/pretrained/`) is one.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import zipfile
from pathlib import Path
from typing import Any, NamedTuple

import torch
from lightning.pytorch.plugins.io import TorchCheckpointIO

from gesture_lit import models
from gesture_lit.data.datamodule import MinMaxScaler
from gesture_lit.infra.atomic import atomic_open
from gesture_lit.models.base import MODEL_CLASSES

# The model classes a checkpoint may name (the run config's model._target_): every GestureModule subclass
# defined, the package's own by importing every module of gesture_lit.models (a new model's module needs no
# line here).
for _module in pkgutil.iter_modules(models.__path__):
    importlib.import_module(f"{models.__name__}.{_module.name}")

# Model arguments that change how a trained model generates, not what was trained: a run may set them anew.
EVALUATION_MODEL_KEYS = ("eval_noise", "F", "p_repeat", "guidance_scale", "sampling_steps")

# Hyper-parameters renamed since checkpoints were first written: old name -> today's. A checkpoint that
# stores an old name loads with today's (the same setting, the same value), so every model trained before a
# rename still loads, the shipped one included.
RENAMED_HYPER_PARAMETERS = {
    "chunk_frames": "F",  # Algorithm 2's chunk length in frames (noise.F), named F all the way down (issue 13)
}


# A checkpoint written by `write_generation_checkpoint` lacks the weights under these prefixes (the critic's).
GENERATION_ONLY = "gesture_lit_generation_only"
TRAINING_ONLY_PREFIXES = ("discriminator.",)


class AtomicCheckpointIO(TorchCheckpointIO):
    """Lightning's checkpoint writer, made atomic on any filesystem: every checkpoint the Trainer saves
    (last.ckpt, best.ckpt, `trainer.save_checkpoint`) goes to a temporary file in the checkpoint's own folder,
    is fsynced and then renamed over the final name (Lightning's own save moves a temporary file, which is a
    copy across filesystems and can leave a truncated file under the final name when the disk fills).
    The Trainer gets it from the trainer config's `plugins`."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path, storage_options: Any | None = None) -> None:
        if storage_options is not None:
            raise TypeError(f"{type(self).__name__} takes no storage_options")
        with atomic_open(path, "wb") as handle:
            torch.save(checkpoint, handle)


class CheckpointError(ValueError):
    """A file that is not a loadable gesture-lit checkpoint; the message names it."""


def read_checkpoint(path: str | Path) -> dict:
    """The checkpoint's contents (tensors and plain values), or CheckpointError naming the file."""
    path = Path(path)
    if path.is_file() and not zipfile.is_zipfile(path):  # what torch.save writes is a zip archive
        raise CheckpointError(
            f"{path}: not a checkpoint (not the zip archive torch.save writes: another kind of file, or "
            "truncated)"
        )
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many kinds for a truncated or foreign file
        reason = str(error).split("\n")[0].strip() or type(error).__name__
        if re.search(r"weights[ _]only", str(error), re.IGNORECASE):  # torch's advice to load it unsafely
            reason = "it holds objects other than tensors and plain values, which are not loaded"
        elif "inline_container" in reason:
            reason = "a zip archive, but not one that torch.save wrote"
        raise CheckpointError(f"{path}: not a loadable checkpoint (corrupt or truncated? {reason})") from None
    if not isinstance(state, dict) or "state_dict" not in state:
        raise CheckpointError(f"{path}: not a Lightning checkpoint (no state_dict inside)")
    return state


def model_class(target: object, path: str | Path = "checkpoint"):
    """The allow-listed class for a config's `model._target_`, or CheckpointError."""
    if not isinstance(target, str) or target not in MODEL_CLASSES:
        raise CheckpointError(
            f"{path}: model class {target!r} is not one of this package's models ({', '.join(MODEL_CLASSES)})"
        )
    return MODEL_CLASSES[target]


def load_model(path: str | Path, target: str | None = None, **evaluation_settings):
    """The model stored at `path` in eval mode; `target` is the class name (default: the stored config's).

    evaluation_settings: values for `EVALUATION_MODEL_KEYS` (others are an error); None values are ignored.
    """
    return _model_from_state(read_checkpoint(path), path, target, evaluation_settings)


class TrainedRun(NamedTuple):
    """A trained run as `load_run` reads it from its checkpoint."""

    model: Any  # the GestureModule, in eval mode
    config: dict  # the run's resolved config (plain values)
    scalers: dict  # "speech", "mfcc", "motion" -> MinMaxScaler to and from the model's (-1, 1) units
    skeleton: dict | None  # the BVH skeleton for the export (`gesture_lit.data.skeleton.skeleton_to_data`)


def load_run(path: str | Path, target: str | None = None, **evaluation_settings) -> TrainedRun:
    """The trained run stored at `path`: its model (as `load_model`: `target` and `evaluation_settings`
    alike), its config, scalers and skeleton. CheckpointError names the file where any is missing or bad."""
    state = read_checkpoint(path)
    if not isinstance(state.get("config"), dict) or "GestureDataModule" not in state:
        raise CheckpointError(f"{path}: not a gesture-lit checkpoint (no config or scalers inside)")
    data_state = state["GestureDataModule"]
    try:
        scalers = {k: MinMaxScaler.from_state_dict(v) for k, v in data_state["scalers"].items()}
        skeleton = data_state.get("skeleton")
    except (KeyError, TypeError, ValueError, AttributeError) as error:
        raise CheckpointError(f"{path}: not a gesture-lit checkpoint ({error})") from None
    model = _model_from_state(state, path, target, evaluation_settings)
    return TrainedRun(model, state["config"], scalers, skeleton)


def current_names(hparams: dict) -> dict:
    """Stored hyper-parameters under today's names (`RENAMED_HYPER_PARAMETERS`); where a checkpoint stores
    both an old name and its new one, the new one's value is kept."""
    old = {RENAMED_HYPER_PARAMETERS[k]: v for k, v in hparams.items() if k in RENAMED_HYPER_PARAMETERS}
    return old | {k: v for k, v in hparams.items() if k not in RENAMED_HYPER_PARAMETERS}


def _model_from_state(state: dict, path: str | Path, target: str | None, evaluation_settings: dict):
    """`load_model` on a checkpoint's contents already read (`read_checkpoint`)."""
    if target is None:
        target = ((state.get("config") or {}).get("model") or {}).get("_target_")
    cls = model_class(target, path)
    unknown = set(evaluation_settings) - set(EVALUATION_MODEL_KEYS)
    if unknown:
        raise ValueError(f"load_model: {sorted(unknown)} are not evaluation settings {EVALUATION_MODEL_KEYS}")
    hparams = dict(state.get("hyper_parameters") or {})
    if any(not isinstance(k, str) or k.startswith("_") for k in hparams):
        raise CheckpointError(f"{path}: unexpected hyper-parameter names {sorted(map(str, hparams))}")
    hparams = current_names(hparams)
    hparams.update({k: v for k, v in evaluation_settings.items() if v is not None and k in hparams})
    generation_only = bool(state.get(GENERATION_ONLY))
    try:
        model = cls(**hparams)
        missing, unexpected = model.load_state_dict(state["state_dict"], strict=not generation_only)
        if generation_only and (
            unexpected or [k for k in missing if not k.startswith(TRAINING_ONLY_PREFIXES)]
        ):
            raise ValueError(f"missing {missing}, unexpected {unexpected}")
    except Exception as error:
        raise CheckpointError(f"{path}: does not fit {cls.__name__} ({error})") from None
    return model.eval()


def write_generation_checkpoint(
    source: str | Path, target: str | Path, evaluation_settings: dict | None = None
) -> Path:
    """Copy of the checkpoint `source` with only what generation needs: the generator's weights (and their
    moving average), hyper-parameters, config, scalers and skeleton; written atomically to `target`.
    `evaluation_settings` (`EVALUATION_MODEL_KEYS` only) replace the stored ones, in the hyper-parameters and
    the config's `model`: a run that reused a stored model (trained by another row, e.g. the unrolled CGAN
    for a Proposed run) generates as that run was evaluated."""
    evaluation_settings = {k: v for k, v in (evaluation_settings or {}).items() if v is not None}
    state = read_checkpoint(source)
    load_model(source, **evaluation_settings)  # it must load as it is
    kept = {k: v for k, v in state["state_dict"].items() if not k.startswith(TRAINING_ONLY_PREFIXES)}
    hparams = current_names(dict(state.get("hyper_parameters") or {}))
    hparams.update({k: v for k, v in evaluation_settings.items() if k in hparams})
    config = state.get("config")
    if isinstance(config, dict) and isinstance(config.get("model"), dict):
        model = dict(config["model"])
        model.update({k: v for k, v in evaluation_settings.items() if k in model})
        config = {**config, "model": model}
    slim = {
        "state_dict": kept,
        "hyper_parameters": hparams,
        "config": config,
        "GestureDataModule": state.get("GestureDataModule"),
        "global_step": state.get("global_step"),
        GENERATION_ONLY: True,
    }
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(target, "wb") as handle:
        torch.save(slim, handle)
    load_model(target)  # and so must the copy
    return target


def _moved_path(value: Any, old: str, new: str) -> Any:
    """A path string under folder `old` as the same name under `new` (other values unchanged)."""
    if isinstance(value, str) and value and Path(value).parent == Path(old):
        return str(Path(new) / Path(value).name)
    return value


def carry_checkpoints(last: str | Path, dirpath: str | Path) -> Path:
    """Copy a run's training checkpoint `last` (and the `best.ckpt` beside it, if any) into the checkpoint
    folder `dirpath` of the run that continues it; returns the copy of `last`, to resume from.

    Lightning's ModelCheckpoint restores its best score only when the checkpoint names the folder it now
    writes to; from another folder it starts the best anew, and the continued run would evaluate the best of
    its own validations only (eval.checkpoint=best), not the best of the whole training. So the callbacks'
    folder and file names in each copy are rewritten to `dirpath`. A checkpoint already in `dirpath` is left
    as it is (its callers have checked that it loads). Raises CheckpointError (naming the file) for a copied
    one that does not load.
    """
    last, dirpath = Path(last), Path(dirpath)
    if last.parent.resolve() == dirpath.resolve():
        return last
    sources = [last] + [p for p in [last.parent / "best.ckpt"] if p.is_file() and p.name != last.name]
    for source in sources:
        state = read_checkpoint(source)
        for key, callback in (state.get("callbacks") or {}).items():
            if not (str(key).startswith("ModelCheckpoint") and isinstance(callback, dict)):
                continue
            old = str(callback.get("dirpath") or last.parent)
            callback["dirpath"] = str(dirpath)
            for name in ("best_model_path", "last_model_path", "kth_best_model_path"):
                callback[name] = _moved_path(callback.get(name), old, str(dirpath))
            callback["best_k_models"] = {
                _moved_path(k, old, str(dirpath)): v for k, v in (callback.get("best_k_models") or {}).items()
            }
        with atomic_open(dirpath / source.name, "wb") as handle:
            torch.save(state, handle)
    return dirpath / last.name
