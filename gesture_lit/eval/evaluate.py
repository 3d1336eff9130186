"""Generate a split with a trained model and score it, in the data's original units.

`evaluate_model` is the end-of-training evaluation: for each generation seed, one motion per utterance of
the split, scored by the paper's KDE log-likelihood protocol (`gesture_lit.eval.kde`); plus the spread
between samples drawn with different noise (0 for a deterministic model) and the squared error to the real
poses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from gesture_lit.eval.kde import average_scores, kde_log_likelihood


def batch_to(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device) if isinstance(v, torch.Tensor) else v for k, v in batch.items()}


@torch.no_grad()
def generate_split(model, loader, seed: int, unscale) -> list[np.ndarray]:
    """One generated motion per sequence of `loader`, in loader order: a list of (T_i, D) float64 arrays in
    original units (`unscale` inverts the pose scaling). The noise comes from a generator seeded by `seed`."""
    was_training = model.training
    model.eval()
    generator = torch.Generator().manual_seed(seed)
    sequences = []
    for batch in loader:
        batch = batch_to(batch, model.device)
        generated = model.generate(batch, model.noise_for(batch, generator)).double().cpu()
        for poses, length in zip(generated, batch["lengths"].tolist()):
            sequences.append(np.asarray(unscale(poses[:length])))
    model.train(was_training)
    return sequences


def real_split(loader, unscale) -> list[np.ndarray]:
    """The real motions of `loader`, in order, as (T_i, D) float64 arrays in original units."""
    sequences = []
    for batch in loader:
        for poses, length in zip(batch["motion"].double(), batch["lengths"].tolist()):
            sequences.append(np.asarray(unscale(poses[:length])))
    return sequences


def evaluate_model(model, datamodule, split: str = "test", seeds: Sequence[int] = (0, 1, 2, 3, 4)) -> dict:
    """KDE log-likelihood (mean and SE averaged over `seeds`), noise spread and MSE on a split.

    Returns a JSON-ready dict; distances are in file units (per value), log-likelihoods in nats per frame.
    """
    if not seeds:
        raise ValueError("eval.seeds is empty: give at least one generation seed")
    loader = datamodule.test_dataloader() if split == "test" else datamodule.val_dataloader()
    unscale = datamodule.unscale_motion
    real = real_split(loader, unscale)
    real_frames = np.concatenate(real)
    samples = {seed: generate_split(model, loader, seed, unscale) for seed in seeds}
    scores = [
        kde_log_likelihood(np.concatenate(samples[seed]), real_frames, n_sequences=len(real))
        for seed in seeds
    ]
    kde = average_scores(scores)
    first = np.concatenate(samples[seeds[0]])
    result = {
        "split": split,
        "n_sequences": len(real),
        "n_frames": int(len(real_frames)),
        "kde_mean": kde["mean"],
        "kde_se": kde["se"],
        "kde_per_seed": [float(s.mean) for s in scores],
        "kde_bandwidths": [float(s.bandwidth) for s in scores],
        "mse": float(np.mean([(np.concatenate(samples[s]) - real_frames) ** 2 for s in seeds])),
        "real_spread": float(np.mean(np.abs(real_frames - real_frames.mean(axis=0)))),
        "noise_spread": 0.0,
    }
    if len(seeds) > 1:
        second = np.concatenate(samples[seeds[1]])
        result["noise_spread"] = float(np.mean(np.abs(first - second)))
    return result


def ground_truth_kde(datamodule, split: str = "test") -> dict:
    """The Ground Truth row: the KDE fit on the real frames themselves, scoring them."""
    loader = datamodule.test_dataloader() if split == "test" else datamodule.val_dataloader()
    real = real_split(loader, datamodule.unscale_motion)
    frames = np.concatenate(real)
    score = kde_log_likelihood(frames, frames, n_sequences=len(real))
    return {"kde_mean": float(score.mean), "kde_se": float(score.se), "kde_bandwidth": float(score.bandwidth)}
