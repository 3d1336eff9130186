"""Learning curves: dev KDE and bone-length error against training iteration, read from runs' TensorBoard logs.

    python -m gesture_lit.commands.curves 'runs=[<run folder>,<run folder>]' out=docs/results/learning_curves.png
    python -m gesture_lit.commands.curves runs=<GAN run folder> discriminator=true out=d_curves.png

A Hydra app on conf/curves.yaml (`--help` lists every setting; exit status as `gesture_lit.commands.runner`'s: 2 where
a run folder has no logs). `discriminator=true` draws instead, one panel per run, what D says at each validation (`DISCRIMINATOR_TAGS`, from
`GanModule`): its mean output on the last training batch's real poses, on the dev split's real poses (a D far
more sure of training sequences than of dev ones has memorised them) and on G's poses for the dev speech.

Each run folder is one `python train.py` run (its `tb/` holds the event files that `GestureModule`'s validation
writes: `val/kde`, `val/bone_error_mean`, ...). A run is labelled by its metrics.json `row` (the Table 1 row
name), else by its folder name. The models write each scalar at its iteration of Algorithm 1 (a validation
after iteration i at step i: `GestureModule.log_scalars`); runs logged before that went through Lightning,
which wrote a validation after iteration i at step i - 1 (the batches that had stepped before it) and an
`epoch` scalar beside every write, so an event file with an `epoch` scalar is read one step later.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

# Panels of the figure: TensorBoard tag -> (axis label, y scale). The KDE spans -1e5 .. -30 over a run, so its
# axis is symmetric-log (linear within 100 nats of 0).
PANELS = {
    "val/kde": ("dev KDE log-likelihood (nats per frame)", "symlog"),
    "val/bone_error_mean": ("dev bone-length error, mean (cm)", "log"),
}

# What D says at each validation (gesture_lit/models/gan.py): tag -> legend label.
DISCRIMINATOR_TAGS = {
    "val/d_real_train": "D(x), training real",
    "val/d_real_dev": "D(x), dev real",
    "val/d_fake_dev": "D(G(z)), dev speech",
}

# The scalar Lightning's logging added to every write (runs logged before `GestureModule.log_scalars`).
LIGHTNING_EPOCH_TAG = "epoch"


def read_scalars(run_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every scalar tag of a run's TensorBoard logs: tag -> (iterations (N,) int, values (N,) float).

    Event files of one run (a resumed run writes several) are merged; a later value at the same step wins.
    Raises FileNotFoundError when the folder holds no event file.
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    files = sorted(Path(run_dir).glob("tb/**/events.out.tfevents.*"), key=lambda p: p.stat().st_mtime)
    if not files:
        raise FileNotFoundError(f"no TensorBoard event file under {Path(run_dir) / 'tb'}")
    merged: dict[str, dict[int, float]] = {}
    for path in files:
        events = EventAccumulator(str(path), size_guidance={"scalars": 0})
        events.Reload()
        tags = events.Tags()["scalars"]
        offset = 1 if LIGHTNING_EPOCH_TAG in tags else 0  # written by Lightning at its batch count
        for tag in tags:
            merged.setdefault(tag, {}).update({e.step + offset: e.value for e in events.Scalars(tag)})
    return {
        tag: (np.array(sorted(points), dtype=int), np.array([points[s] for s in sorted(points)], dtype=float))
        for tag, points in merged.items()
    }


def run_label(run_dir: Path) -> str:
    """The Table 1 row a run scored (metrics.json "row"), else its folder name."""
    try:
        return str(json.loads((Path(run_dir) / "metrics.json").read_text())["row"])
    except (OSError, ValueError, KeyError, TypeError):
        return Path(run_dir).name


def learning_curve_figure(curves: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]):
    """A matplotlib figure with one panel per entry of PANELS; curves: label -> read_scalars(...) of a run.

    A run lacking a panel's tag (the baseline logs no noise spread, say) is left out of that panel only.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(PANELS), figsize=(6 * len(PANELS), 4), squeeze=False)
    for axis, (tag, (ylabel, scale)) in zip(axes[0], PANELS.items()):
        for label, scalars in curves.items():
            if tag in scalars:
                iterations, values = scalars[tag]
                axis.plot(iterations, values, marker="o", markersize=3, label=label)
        axis.set_yscale(scale, **({"linthresh": 100.0} if scale == "symlog" else {}))
        axis.set_xlabel("training iteration (Algorithm 1)")
        axis.set_ylabel(ylabel)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    return figure


def discriminator_figure(curves: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]):
    """One panel per run (label -> read_scalars(...)) with the `DISCRIMINATOR_TAGS` curves, on [0, 1]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = min(3, len(curves))
    rows = -(-len(curves) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4.5 * columns, 3.4 * rows), squeeze=False)
    for axis in axes.flat[len(curves) :]:
        axis.set_visible(False)
    for axis, (label, scalars) in zip(axes.flat, curves.items()):
        for tag, name in DISCRIMINATOR_TAGS.items():
            if tag in scalars:
                axis.plot(*scalars[tag], marker="o", markersize=3, label=name)
        axis.axhline(0.5, color="grey", linewidth=0.8, linestyle=":")
        axis.set_ylim(0.0, 1.0)
        axis.set_title(label, fontsize=9)
        axis.set_xlabel("training iteration (Algorithm 1)")
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=7)
    figure.tight_layout()
    return figure
