"""Generate a split with a trained model and score it, in the data's original units.

`evaluate_model` is the end-of-training evaluation: for each generation seed, one motion per utterance of
the split, scored by the paper's KDE log-likelihood protocol (`gesture_lit.eval.kde`); plus the spread
between samples drawn with different noise (0 for a deterministic model) and the squared error to the real
poses.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
import torch

from gesture_lit.data.synthetic import classify_phrase_modes, phrase_intervals
from gesture_lit.eval.kde import average_scores, kde_log_likelihood
from gesture_lit.eval.motion import (
    JOINT_GROUPS,
    diversity,
    mode_coverage,
    motion_report,
    speed_bins,
    speed_histogram,
    speed_histogram_figure,
)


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


def corpus_plans(utterances) -> list[dict] | None:
    """The synthetic corpus's truth (phrases, drawn modes) beside each utterance's BVH, or None when any is
    missing (a real corpus)."""
    paths = [u.bvh.with_suffix(".json") for u in utterances]
    if not all(p.is_file() for p in paths):
        return None
    return [json.loads(p.read_text()) for p in paths]


def motion_measures(
    samples: dict[int, list[np.ndarray]], real: list[np.ndarray], datamodule, split: str
) -> dict:
    """Speed-histogram Hellinger distances, dynamics, diversity and (synthetic corpus) mode coverage."""
    fps, joints = datamodule.settings.fps, list(datamodule.settings.joints)
    first = samples[next(iter(samples))]
    report = motion_report(first, real, fps=fps, joint_names=joints)
    measures = {
        "hellinger": {group: values["hellinger"] for group, values in report["groups"].items()},
        "dynamics": report["dynamics"],
    }
    if len(samples) > 1:
        per_utterance = [
            diversity([samples[s][i] for s in samples], joint_names=joints) for i in range(len(real))
        ]
        measures["diversity"] = float(np.mean(per_utterance))
    plans = corpus_plans(datamodule.splits[split])
    if plans is not None:
        coverage = mode_coverage(first, plans, fps=fps, joint_names=joints)
        real_coverage = mode_coverage(real, plans, fps=fps, joint_names=joints)
        measures["mode_tv"] = coverage["tv_distance"]
        measures["mode_distribution"] = coverage["distribution"]
        measures["modes_seen"] = coverage["modes_seen"]
        # The same measure on the real test motions: the floor set by the split's finite number of phrases.
        measures["mode_tv_of_real_data"] = real_coverage["tv_distance"]
        measures["n_phrases"] = coverage["n_phrases"]
        # Sanity check of the classification rule on the real motions (their drawn modes are known).
        drawn = [phrase["mode"] for plan in plans for phrase in plan["phrases"]]
        found = [
            label
            for poses, plan in zip(real, plans)
            for label in classify_phrase_modes(poses, phrase_intervals(plan), fps=fps, joint_names=joints)
        ]
        measures["rule_accuracy_on_real"] = float(np.mean([a == b for a, b in zip(drawn, found)]))
    return measures


def speed_histogram_figures(
    samples: list[np.ndarray], real: list[np.ndarray], datamodule, label: str
) -> dict:
    """The paper's Figures 3-5: speed histograms (all joints, shoulders, wrists), generated against real."""
    fps, joints = datamodule.settings.fps, list(datamodule.settings.joints)
    figures = {}
    for group in JOINT_GROUPS:
        try:
            edges = speed_bins(real, fps=fps, group=group, joint_names=joints)
        except ValueError:  # a skeleton without this group's joints
            continue
        real_hist = speed_histogram(real, fps=fps, group=group, joint_names=joints, bins=edges)
        generated_hist = speed_histogram(samples, fps=fps, group=group, joint_names=joints, bins=edges)
        figures[group] = speed_histogram_figure(real_hist, {label: generated_hist}, title=f"speed: {group}")
    return figures


def evaluate_model(model, datamodule, split: str = "test", seeds: Sequence[int] = (0, 1, 2, 3, 4)) -> dict:
    """KDE log-likelihood (mean and SE averaged over `seeds`), noise spread, MSE and motion measures.

    Returns a JSON-ready dict (distances in file units per value, log-likelihoods in nats per frame) and, under
    the key "_samples", the generated motions of each seed (removed before writing).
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
    result["motion"] = motion_measures(samples, real, datamodule, split)
    result["_samples"] = samples
    result["_real"] = real
    return result


def ground_truth_kde(datamodule, split: str = "test") -> dict:
    """The Ground Truth row: the KDE fit on the real frames themselves, scoring them."""
    loader = datamodule.test_dataloader() if split == "test" else datamodule.val_dataloader()
    real = real_split(loader, datamodule.unscale_motion)
    frames = np.concatenate(real)
    score = kde_log_likelihood(frames, frames, n_sequences=len(real))
    return {"kde_mean": float(score.mean), "kde_se": float(score.se), "kde_bandwidth": float(score.bandwidth)}
