"""Shipping a run's model inside the package (gesture_lit/pretrained/), which `python generate.py audio=<wav>`
uses when no run is found:

    default.ckpt   the default preset's generator (`write_generation_checkpoint`: no discriminator, no
                   optimizer states), with its scalers, feature settings and skeleton, so generation needs
                   neither the training corpus nor a run folder
    default.json   its test metrics and the exact command that trained it

To replace it with another run's model (a maintainer's step, then commit both files), `ship` below, run by
`python -m gesture_lit.commands.pretrained run=<run folder> [which=last|best]`.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from gesture_lit.infra.atomic import write_json_atomic
from gesture_lit.pretrained import SHIPPED_CHECKPOINT, SHIPPED_FACTS
from gesture_lit.workflows.checkpoint import EVALUATION_MODEL_KEYS, write_generation_checkpoint
from gesture_lit.workflows.store import reused_store_checkpoint

# Overrides that say where a run wrote, not what it trained: left out of the shipped command.
WHERE_OVERRIDES = ("task_name=", "paths.")

# What of a run's metrics.json the facts keep.
FACT_KEYS = ("row", "model", "seed", "iterations", "fit_seconds", "test", "ground_truth", "references")


# An interpolation of another key, ${noise.F}: followed by `evaluation_settings` (a resolver's is refused).
PLAIN_INTERPOLATION = re.compile(r"\$\{([\w.]+)\}")


def evaluation_settings(run_folder: Path) -> dict:
    """The run's own `EVALUATION_MODEL_KEYS` (model.eval_noise, F, p_repeat) from its .hydra/config.yaml;
    none where the run folder has no config (its checkpoint's own settings then stand). Plain interpolations
    (`${noise.F}`) are followed; a resolver's (`${oc.env:HOME}`) ValueError names the key: it would fix a value
    of this machine into the shipped checkpoint."""
    from omegaconf import OmegaConf

    path = run_folder / ".hydra" / "config.yaml"
    if not path.is_file():
        return {}
    raw = OmegaConf.to_container(OmegaConf.load(path), resolve=False)

    def lookup(dotted: str):
        node = raw
        for part in dotted.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        return node

    settings = {}
    for key in EVALUATION_MODEL_KEYS:
        if key not in (raw.get("model") or {}):
            continue
        value, followed = lookup(f"model.{key}"), 0
        while isinstance(value, str) and (plain := PLAIN_INTERPOLATION.fullmatch(value)) and followed < 10:
            value, followed = lookup(plain[1]), followed + 1
        if isinstance(value, str) and "${" in value:
            raise ValueError(f"{path}: model.{key} is {value!r}, not a value of the run: not shipping it")
        settings[key] = value
    return settings


def ship(
    run_folder: str | Path,
    which: str | None = None,
    checkpoint: Path = SHIPPED_CHECKPOINT,
    facts_path: Path = SHIPPED_FACTS,
) -> tuple[Path, Path]:
    """Write the run's checkpoint and facts as the shipped model (or to the paths given); returns them.
    `which`: last or best; default the checkpoint the run's test metrics were computed with."""
    import yaml

    run_folder = Path(run_folder)
    metrics = json.loads((run_folder / "metrics.json").read_text())
    if metrics.get("status") != "ok":
        raise ValueError(
            f"{run_folder}: the run is marked {metrics.get('status')!r}, not ok; not shipping it"
        )
    overrides = yaml.safe_load((run_folder / ".hydra" / "overrides.yaml").read_text()) or []
    if which is None:
        which = (metrics.get("evaluated_checkpoint") or {}).get("file", "last.ckpt").removesuffix(".ckpt")
    source = run_folder / "checkpoints" / f"{which}.ckpt"
    source_name = f"{which}.ckpt of {run_folder.name}"
    stored = reused_store_checkpoint(metrics)
    if not source.is_file() and stored is not None:  # the store entry holds the checkpoint the run evaluated
        trained_in = Path(metrics.get("trained_in", stored.parent)).name
        source, source_name = stored, f"the evaluated checkpoint of {trained_in}"
    write_generation_checkpoint(source, checkpoint, evaluation_settings(run_folder))
    facts = {
        # task_name and paths.* only say where the run wrote (the corpus enters the training relative to
        # paths.cache_dir): the command that trains the same model leaves them out.
        "command": " ".join(
            ["python train.py", *(o for o in overrides if not o.startswith(WHERE_OVERRIDES))]
        ),
        "checkpoint": source_name,
        **{k: metrics[k] for k in FACT_KEYS if k in metrics},
    }
    write_json_atomic(facts_path, facts)
    return checkpoint, facts_path
