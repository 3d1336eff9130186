"""Generate a split with a trained model and score it, in the data's original units.

`score_samples` is the one scoring function: motions for each generation seed, one per utterance of the split,
scored by the paper's KDE log-likelihood protocol (`gesture_lit.eval.kde`), the spread between samples drawn
with different noise (0 for a deterministic model), the squared error to the real poses, the bone-length
error against the training data's links (`gesture_lit.data.skeleton`) and the motion measures (speed histograms,
dynamics, diversity; on the embedded corpus mode coverage and speech timing) and, given a prepared
`gesture_lit.eval.standard.GestureMetrics`, the field's standard metrics (FGD, beat consistency, L1 diversity,
CCA) with the timing score against its shift null ("gesture_metrics"). `evaluate_model` generates with
a model and scores; `reference_scores` scores what brackets a model (the corpus's true sampler, and real
motion assigned to the wrong speech; `cached_reference_scores` keeps them per data and settings). A new metric
goes into `score_samples` (or `motion_measures`) and is then reported for every model and reference;
its entry in `gesture_lit.eval.measures.MEASURES` puts it into Table 1. `sample_distances` (squared error, noise and real spread) is
shared with dev-set validation (`gesture_lit.models.base`), so both compute them alike.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from gesture_lit.data.corpus_truth import accent_times, classify_phrase_modes, phrase_intervals
from gesture_lit.data.skeleton import JOINT_GROUPS, bone_length_error, joint_roles
from gesture_lit.data.synthetic import sample_motion
from gesture_lit.eval.kde import average_scores, kde_log_density, kde_log_likelihood, select_bandwidth
from gesture_lit.eval.measures import registry_key
from gesture_lit.eval.motion import (
    diversity,
    mode_coverage,
    motion_report,
    speed_bins,
    speed_histogram,
    speed_histogram_figure,
)
from gesture_lit.eval.timing import speech_timing
from gesture_lit.infra.atomic import write_json_atomic

log = logging.getLogger(__name__)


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
    missing (a real corpus) or an utterance is a piece of its files (a plan describes a whole file)."""
    if any(u.end_s is not None for u in utterances):
        return None
    paths = [u.bvh.with_suffix(".json") for u in utterances]
    if not all(p.is_file() for p in paths):
        return None
    return [json.loads(p.read_text()) for p in paths]


def prepare_gesture_metrics(gesture_metrics, datamodule):
    """`gesture_metrics` (a `GestureMetrics`, or None) prepared on the datamodule's training motion: its FGD
    extractor trained once per corpus and settings (cached). Returns it."""
    if gesture_metrics is not None and gesture_metrics.enabled and not gesture_metrics.ready:
        train = [item["motion"].astype(np.float64) for item in datamodule.features["train"]]
        gesture_metrics.prepare(train, datamodule.settings.fps, joint_roles(datamodule.settings.joints))
    return gesture_metrics


def speech_energies(items) -> list[np.ndarray]:
    """Each feature item's (T_i,) speech energy contour (the prosody's column 0), cut to its motion's length."""
    return [item["speech"][: len(item["motion"]), 0].astype(np.float64) for item in items]


def speech_pitches(items) -> list[np.ndarray]:
    """Each feature item's (T_i,) f0 contour (the prosody's column 3, 0 where unvoiced), cut to its motion's
    length: where the timing score finds its f0 accents."""
    return [item["speech"][: len(item["motion"]), 3].astype(np.float64) for item in items]


def split_speech(
    datamodule, split: str
) -> tuple[list[np.ndarray], list[np.ndarray] | None, list[np.ndarray]]:
    """Each utterance's (T_i,) speech energy contour (the prosody's column 0, cut to the motion's length),
    on the embedded corpus its accent times (s; None for a real corpus), and its (T_i,) f0 contour (column 3):
    the speech side of beat consistency and of the timing score, in `GestureMetrics.score`'s order."""
    energies = speech_energies(datamodule.features[split])
    plans = corpus_plans(datamodule.splits[split])
    accents = None if plans is None else [np.array(accent_times(plan)) for plan in plans]
    return energies, accents, speech_pitches(datamodule.features[split])


def motion_measures(
    samples: dict[int, list[np.ndarray]], real: list[np.ndarray], datamodule, split: str
) -> dict:
    """Speed-histogram Hellinger distances, dynamics, diversity and (synthetic corpus) mode coverage."""
    fps, joints = datamodule.settings.fps, joint_roles(datamodule.settings.joints)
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
        measures["speech_timing"] = speech_timing(first, plans, fps=fps, joint_names=joints)
        measures["speech_timing_of_real_data"] = speech_timing(real, plans, fps=fps, joint_names=joints)
    return measures


def speed_histogram_figures(
    samples: list[np.ndarray], real: list[np.ndarray], datamodule, label: str
) -> dict:
    """The paper's Figures 3-5: speed histograms (all joints, shoulders, wrists), generated against real."""
    fps, joints = datamodule.settings.fps, joint_roles(datamodule.settings.joints)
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


def _split_loader(datamodule, split: str):
    return datamodule.test_dataloader() if split == "test" else datamodule.val_dataloader()


def sample_distances(
    generated: Sequence[np.ndarray], real: np.ndarray, second: np.ndarray | None = None
) -> dict[str, float]:
    """How far generations lie from the real frames, and from each other: used by validation
    (`GestureModule`, one seed) and by `score_samples` (every evaluation seed).

    generated: the (N, D) frames of each generation seed, aligned with the real frames `real` (N, D).
    second: another generation of the same speech with other noise, compared with generated[0]; default
        generated[1] where there is one.
    Returns, in the frames' units: "mse", the mean squared error averaged over the generations;
    "real_spread", the real frames' mean absolute deviation from their mean (the scale of the next);
    "noise_spread", the mean absolute difference between generated[0] and the second generation (0 without
    one; 0 for a deterministic model).
    """
    if second is None and len(generated) > 1:
        second = generated[1]
    return {
        "mse": float(np.mean([(frames - real) ** 2 for frames in generated])),
        "real_spread": float(np.mean(np.abs(real - real.mean(axis=0)))),
        "noise_spread": 0.0 if second is None else float(np.mean(np.abs(generated[0] - second))),
    }


def score_samples(
    samples: dict[int, list[np.ndarray]],
    real: list[np.ndarray],
    datamodule,
    split: str,
    fixed_bandwidth: float | None = None,
    gesture_metrics=None,
) -> dict:
    """Score motions against the split's real ones (see the module docstring).

    samples: generation seed -> one (T_i, D) motion per utterance of the split, in loader order, file units.
    real: the split's real motions in the same order.
    fixed_bandwidth: also score the KDE at this one bandwidth (file units; `reference_bandwidth`), as
        "kde_fixed_bandwidth": {"bandwidth", "mean", "per_seed"}, so that no step of the bandwidth grid
        (~8 nats in 33-D) decides a comparison between rows.
    Returns a JSON-ready dict: distances in file units (per value; bone errors per link), log-likelihoods in
    nats per frame.
    """
    seeds = list(samples)
    real_frames = np.concatenate(real)
    scores = [
        kde_log_likelihood(np.concatenate(samples[seed]), real_frames, n_sequences=len(real))
        for seed in seeds
    ]
    kde = average_scores(scores)
    parents = datamodule.parents
    result = {
        "split": split,
        "n_sequences": len(real),
        "n_frames": int(len(real_frames)),
        "kde_mean": kde["mean"],
        "kde_se": kde["se"],
        "kde_per_seed": [float(s.mean) for s in scores],
        "kde_bandwidths": [float(s.bandwidth) for s in scores],
        **sample_distances([np.concatenate(samples[seed]) for seed in seeds], real_frames),
        "bone_length_error": bone_length_error(
            [m for seed in seeds for m in samples[seed]], parents, datamodule.reference_link_lengths()
        ),
    }
    if fixed_bandwidth is not None:
        per_seed = [
            float(kde_log_density(np.concatenate(samples[s]), real_frames, fixed_bandwidth).mean())
            for s in seeds
        ]
        result["kde_fixed_bandwidth"] = {
            "bandwidth": float(fixed_bandwidth),
            "mean": float(np.mean(per_seed)),
            "per_seed": per_seed,
        }
    result["motion"] = motion_measures(samples, real, datamodule, split)
    if gesture_metrics is not None and gesture_metrics.ready:
        result["gesture_metrics"] = gesture_metrics.score(samples, real, *split_speech(datamodule, split))
    return result


def evaluate_model(
    model,
    datamodule,
    split: str = "test",
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    fixed_bandwidth: float | None = None,
    gesture_metrics=None,
) -> dict:
    """`score_samples` of the model's motions for each generation seed (and at `fixed_bandwidth`, and with
    `gesture_metrics`).

    Returns its dict and, under the keys "_samples" and "_real", the generated motions of each seed and the
    real ones (removed before writing).
    """
    if not seeds:
        raise ValueError("eval.seeds is empty: give at least one generation seed")
    loader = _split_loader(datamodule, split)
    unscale = datamodule.unscale_motion
    real = real_split(loader, unscale)
    samples = {seed: generate_split(model, loader, seed, unscale) for seed in seeds}
    result = score_samples(samples, real, datamodule, split, fixed_bandwidth, gesture_metrics)
    result["_samples"] = samples
    result["_real"] = real
    return result


def true_sampler_motions(
    datamodule, split: str, seed: int, lengths: Sequence[int]
) -> list[np.ndarray] | None:
    """The embedded corpus's own generator for the split's speech: fresh modes and sway per utterance
    (`synthetic.sample_motion`, never the file's own seed), through the data's joints and frame rate; None
    for a real corpus."""
    plans = corpus_plans(datamodule.splits[split])
    if plans is None:
        return None
    settings = datamodule.settings
    motions = []
    for plan, length in zip(plans, lengths):
        bvh, _ = sample_motion(plan, seed=1_000_003 * (seed + 1) + int(plan["id"]), fps=settings.fps)
        positions = bvh.positions(translation_channels=settings.translation_channels)[
            :, bvh.index(settings.joints)
        ]
        positions = positions.reshape(len(positions), -1)
        if len(positions) < length:  # rounding of the duration: hold the last frame
            positions = np.concatenate([positions, np.repeat(positions[-1:], length - len(positions), 0)])
        motions.append(positions[:length])
    return motions


def mismatched_motions(datamodule, seed: int, lengths: Sequence[int]) -> list[np.ndarray]:
    """Real training motion that ignores the speech: for each length, a random crop of a random training
    utterance (one at least as long, where there is one; tiled otherwise)."""
    rng = np.random.default_rng([seed, 7])
    train = [item["motion"].astype(np.float64) for item in datamodule.features["train"]]
    motions = []
    for length in lengths:
        candidates = [m for m in train if len(m) >= length] or train
        motion = candidates[rng.integers(len(candidates))]
        if len(motion) < length:
            motion = np.concatenate([motion] * (length // len(motion) + 1))
        start = rng.integers(len(motion) - length + 1)
        motions.append(motion[start : start + length])
    return motions


def reference_scores(
    datamodule,
    split: str = "test",
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    fixed_bandwidth: float | None = None,
    gesture_metrics=None,
) -> dict:
    """`score_samples` of the references that bracket a model: "true_sampler" (the corpus's own generator,
    the achievable ceiling; embedded corpus only) and "mismatched_real_motion" (real motion that ignores the
    speech: what the pooled-frame KDE alone cannot tell from a good model)."""
    real = real_split(_split_loader(datamodule, split), datamodule.unscale_motion)
    lengths = [len(m) for m in real]
    references = {}
    true = {seed: true_sampler_motions(datamodule, split, seed, lengths) for seed in seeds}
    if all(m is not None for m in true.values()):
        references["true_sampler"] = score_samples(
            true, real, datamodule, split, fixed_bandwidth, gesture_metrics
        )
    mismatched = {seed: mismatched_motions(datamodule, seed, lengths) for seed in seeds}
    references["mismatched_real_motion"] = score_samples(
        mismatched, real, datamodule, split, fixed_bandwidth, gesture_metrics
    )
    return references


# Part of every cached reference score's key: bump it when a change to the scoring changes what the same data
# and settings score (cache entries of the old code are then not read).
# 2: the timing score (gesture_metrics.timing); 3: stroke and hold wrist speeds, shifted beat error.
REFERENCES_CODE_VERSION = 3


def references_key(
    datamodule,
    split: str,
    seeds: Sequence[int],
    fixed_bandwidth: float | None = None,
    gesture_metrics=None,
) -> str:
    """A digest of everything `reference_scores` reads: the training and split features (every array), the
    split's real motion in file units, the corpus truth of the split, the skeleton, the seeds, the fixed
    bandwidth, the standard metrics' settings and extractor, and `REFERENCES_CODE_VERSION`."""
    digest = hashlib.sha256()

    def add(value) -> None:
        if isinstance(value, np.ndarray):
            digest.update(f"{value.dtype}{value.shape}".encode())
            digest.update(np.ascontiguousarray(value).tobytes())
        else:
            digest.update(json.dumps(value, sort_keys=True, default=repr).encode())

    add([REFERENCES_CODE_VERSION, split, [int(s) for s in seeds], fixed_bandwidth, list(datamodule.parents)])
    add(registry_key())
    for name in ("train", split):
        for item in datamodule.features[name]:
            for key in sorted(item):
                add(key)
                value = item[key]
                add(value.numpy() if isinstance(value, torch.Tensor) else value)
    for motion in real_split(_split_loader(datamodule, split), datamodule.unscale_motion):
        add(motion)
    add(corpus_plans(datamodule.splits[split]))
    if gesture_metrics is not None and gesture_metrics.ready:
        add(gesture_metrics.extractor_facts())
        add([gesture_metrics.sigma_s, gesture_metrics.prominence, gesture_metrics.onset_height])
        add([gesture_metrics.onset_gap_s, repr(gesture_metrics.fgd_settings)])
        add([gesture_metrics.timing_sigma_s, gesture_metrics.timing_min_shift_s])
        add(gesture_metrics.f0_prominence)
    return digest.hexdigest()[:16]


def cached_reference_scores(
    cache_dir: str | Path | None,
    datamodule,
    split: str = "test",
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    fixed_bandwidth: float | None = None,
    gesture_metrics=None,
) -> dict:
    """`reference_scores`, read from `<cache_dir>/<references_key>.json` where an earlier run wrote them (they
    depend on the data and settings only, never on a model: every job of a Table 1 sweep scores the same
    references) and written there otherwise. A missing, unreadable or bad entry (`references_problem`) is
    computed again, and a bad one reported; cache_dir None always computes. The entry is JSON, read as data. Both paths return the JSON form (string keys)."""

    def score() -> dict:
        scores = reference_scores(datamodule, split, seeds, fixed_bandwidth, gesture_metrics)
        return json.loads(json.dumps(scores))  # the form an entry reads back in

    if cache_dir is None:
        return score()
    key = references_key(datamodule, split, seeds, fixed_bandwidth, gesture_metrics)
    path = Path(cache_dir) / f"{key}.json"
    try:
        cached = json.loads(path.read_text())
    except FileNotFoundError:
        cached = None
    except (OSError, ValueError) as error:
        log.warning("references cache: ignoring unreadable entry %s (%s); scoring again", path, error)
        cached = None
    if cached is not None:
        problem = references_problem(cached, split, len(seeds), fixed_bandwidth)
        if problem is None:
            return cached
        log.warning("references cache: ignoring bad entry %s (%s); scoring again", path, problem)
    scores = score()
    write_json_atomic(path, scores)  # creates the folder
    return scores


def references_problem(cached: object, split: str, n_seeds: int, fixed_bandwidth: float | None) -> str | None:
    """Why a references-cache entry read back is not `reference_scores` of `split` over `n_seeds` seeds (with
    the fixed bandwidth's scores where `fixed_bandwidth` is given); None where it is."""

    def finite(value: object) -> bool:
        return isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)

    if not isinstance(cached, dict) or "mismatched_real_motion" not in cached:
        return "no mismatched_real_motion scores"
    unknown = sorted(set(cached) - {"true_sampler", "mismatched_real_motion"})
    if unknown:
        return f"unknown references {', '.join(map(str, unknown))}"
    for name, scores in cached.items():
        if not isinstance(scores, dict) or scores.get("split") != split:
            return f"{name}: not scores of the {split} split"
        per_seed = scores.get("kde_per_seed")
        if not (finite(scores.get("kde_mean")) and isinstance(per_seed, list) and len(per_seed) == n_seeds):
            return f"{name}: no finite kde_mean over {n_seeds} seeds"
        if not all(finite(value) for value in per_seed):
            return f"{name}: kde_per_seed is not finite numbers"
        fixed = scores.get("kde_fixed_bandwidth")
        if fixed_bandwidth is not None and not (isinstance(fixed, dict) and finite(fixed.get("mean"))):
            return f"{name}: no finite kde_fixed_bandwidth mean"
    return None


def reference_bandwidth(datamodule, split: str = "test", seeds: Sequence[int] = (0, 1, 2, 3, 4)) -> float:
    """The one bandwidth every row is also scored at (file units): the median of the bandwidths the paper's
    cross-validation picks for real motion of the split's lengths that is not the split's own
    (`mismatched_motions`, one draw per seed). It depends on the corpus and the seeds only, never on a model,
    and is what a model whose poses were exactly real would be scored with."""
    real = real_split(_split_loader(datamodule, split), datamodule.unscale_motion)
    lengths = [len(m) for m in real]
    chosen = [
        select_bandwidth(np.concatenate(mismatched_motions(datamodule, seed, lengths)))[0] for seed in seeds
    ]
    return float(np.median(chosen))


def ground_truth_kde(
    datamodule, split: str = "test", fixed_bandwidth: float | None = None, gesture_metrics=None
) -> dict:
    """The Ground Truth row: the KDE fit on the real frames themselves, scoring them (and at
    `fixed_bandwidth`, as "kde_fixed_bandwidth": {"bandwidth", "mean"}; with `gesture_metrics`, the real
    motion's own standard metrics, `GestureMetrics.score_real`, as "gesture_metrics")."""
    real = real_split(_split_loader(datamodule, split), datamodule.unscale_motion)
    frames = np.concatenate(real)
    score = kde_log_likelihood(frames, frames, n_sequences=len(real))
    result = {
        "kde_mean": float(score.mean),
        "kde_se": float(score.se),
        "kde_bandwidth": float(score.bandwidth),
    }
    if fixed_bandwidth is not None:
        mean = float(kde_log_density(frames, frames, fixed_bandwidth).mean())
        result["kde_fixed_bandwidth"] = {"bandwidth": float(fixed_bandwidth), "mean": mean}
    if gesture_metrics is not None and gesture_metrics.ready:
        result["gesture_metrics"] = gesture_metrics.score_real(real, *split_speech(datamodule, split))
    return result
