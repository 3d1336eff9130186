"""`python -m gesture_lit.commands.score generated=<folder or file> real=<folder> ...`: any system's motion
scored as Table 1 scores a model; what it reads and computes: `gesture_lit.workflows.score`. A Hydra app on
conf/score.yaml (`--help`); exit status 0, 2 for bad input (`gesture_lit.commands.runner`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.data.bvh import load_bvh
from gesture_lit.data.prepare import FeatureSettings
from gesture_lit.data.skeleton import (
    choose_skeleton,
    joint_roles,
    map_joints,
)
from gesture_lit.eval.evaluate import score_samples
from gesture_lit.eval.fgd import ExtractorError, FgdExtractor
from gesture_lit.infra.atomic import write_json_atomic
from gesture_lit.workflows.score import (
    MOTION_SUFFIXES,
    RealUtterance,
    ScoredCorpus,
    ScoreError,
    align_pairs,
    list_real,
    load_generated,
    load_real,
    skeleton_parents,
)

# ----------------------------------------------------------------------------------------------------------
# The command


def prepare_metrics(cfg: DictConfig, real: list[RealUtterance], settings: FeatureSettings):
    """The configured `GestureMetrics`, its extractor from `reference` (see the module docstring)."""

    metrics = instantiate(cfg.metrics)
    reference = cfg.reference
    if reference is not None and Path(str(reference)).expanduser().is_file():
        path = Path(str(reference)).expanduser()
        try:
            extractor = FgdExtractor.load(path)
        except ExtractorError as error:  # names the file
            raise ScoreError(str(error)) from None
        except OSError as error:
            raise ScoreError(f"{path}: cannot read it ({error.strerror or error})") from None
        if extractor.joint_names != joint_roles(settings.joints):
            raise ScoreError(
                f"{path}: an extractor of the joints {extractor.joint_names}, not {joint_roles(settings.joints)}"
            )
        return metrics.use_extractor(extractor, settings.fps), str(path)
    if reference is None:
        training, what = [u.motion for u in real], "the real motions themselves"
    else:
        root = Path(str(reference)).expanduser()
        split = "train" if (root / "speech").is_dir() else "all"
        training = [u.motion for u in load_real(root, split, settings)]
        what = f"{root} ({split})"
    return metrics.prepare(training, settings.fps, joint_roles(settings.joints)), what


def scored_joints(cfg: DictConfig, real_root: Path) -> tuple[str, ...]:
    """The BVH node names scored, in the pose's column order: `joints`, or those of the skeleton map
    `skeleton` (a name of `skeleton_maps`, or auto: the first map that fits), checked against the first real
    BVH (one error listing the missing joints and the closest node names)."""
    if cfg.get("skeleton") is None:
        return tuple(cfg.joints)
    maps = OmegaConf.to_container(cfg.skeleton_maps)
    first = next((m for _, m, _ in list_real(real_root, "all") if m.suffix.lower() == ".bvh"), None)
    try:
        if first is None and cfg.skeleton in maps:  # nothing to check it on (.npy only)
            return map_joints(maps[cfg.skeleton], f"skeleton map {cfg.skeleton!r}")
        if first is None:
            raise ScoreError(f"skeleton={cfg.skeleton}: {real_root} has no real .bvh file to choose a map by")
        name, joints = choose_skeleton(
            load_bvh(first).joint_names, str(cfg.skeleton), maps, str(first), "skeleton"
        )
    except ValueError as error:
        raise ScoreError(str(error)) from None
    print(f"score: skeleton map {name!r} (checked on {first})", file=sys.stderr)
    return joints


def score_command(cfg: DictConfig) -> list[Path]:
    """Score `generated` against `real` (conf/score.yaml); returns [the JSON written]."""

    for key in ("generated", "real"):
        if OmegaConf.is_missing(cfg, key):
            raise ScoreError(f"{key}=<path> is required")
    if cfg.split not in ("train", "dev", "test", "all"):
        raise ScoreError(f"split must be train, dev, test or all, got {cfg.split!r}")
    settings = FeatureSettings(
        fps=float(cfg.fps),
        joints=scored_joints(cfg, Path(str(cfg.real)).expanduser()),
        resample_method=str(cfg.resample_method),
        translation_channels=bool(cfg.translation_channels),
        align_tolerance_s=float(cfg.align_tolerance_s),
    )
    if cfg.generated_type not in (None, "npy", "bvh"):
        raise ScoreError(f"generated_type must be npy, bvh or null, got {cfg.generated_type!r}")
    suffixes = MOTION_SUFFIXES if cfg.generated_type is None else (f".{cfg.generated_type}",)
    real = load_real(Path(str(cfg.real)).expanduser(), str(cfg.split), settings)
    names = {u.name for u in real}
    samples = load_generated(Path(str(cfg.generated)).expanduser(), names, settings, suffixes)
    aligned = align_pairs(samples, real, settings.align_tolerance_s, settings.fps)
    with_audio = all(u.speech is not None for u in real)
    if not with_audio:
        without = [u.name for u in real if u.speech is None]
        print(
            f"score: no WAV beside {len(without)} real utterance(s) ({', '.join(without[:3])}...): BC and "
            "timing need the speech and are left out",
            file=sys.stderr,
        )
    for u in real:
        if u.speech is None:  # no WAV: BC and timing are left out (a zero contour has no onsets)
            u.speech = np.zeros((len(u.motion), 6))
    metrics, reference = prepare_metrics(cfg, real, settings)
    corpus = ScoredCorpus(real, settings, skeleton_parents(real, settings.joints))
    result = score_samples(aligned, [u.motion for u in real], corpus, "test", None, metrics)
    if not with_audio:
        for key in ("bc", "timing", "timing_gain"):
            result["gesture_metrics"].pop(key, None)
            result["gesture_metrics"]["per_seed"].pop(key, None)
    result.update(
        generated=str(cfg.generated),
        real=str(cfg.real),
        fgd_reference=reference,
        fgd_extractor=metrics.extractor_facts(),
        joints=list(settings.joints),
        n_samples=len(aligned),
        utterances=[u.name for u in real],
    )
    out = (
        Path(str(cfg.out)).expanduser()
        if cfg.out
        else Path(str(cfg.paths.log_dir))
        / "scores"
        / (f"{Path(str(cfg.generated)).expanduser().resolve().name}.json")
    )
    write_json_atomic(out, result)
    print(report(result))
    return [out]


def report(result: dict) -> str:
    """The headline numbers, one a line."""
    standard = result.get("gesture_metrics", {})
    lines = [
        f"{result['n_sequences']} utterances, {result['n_frames']} frames, {result['n_samples']} sample(s) each",
        f"KDE log-likelihood  {result['kde_mean']:.2f} +- {result['kde_se']:.2f} (nats per frame)",
    ]
    names = {
        "fgd": "FGD", "fgd_raw": "FGD (raw)", "bc": "BC", "bc_accents": "BC (accents)",
        "timing": "Timing", "timing_accents": "Timing (accents)",
        "l1_diversity": "L1 diversity", "l1_sample_diversity": "L1 sample diversity", "cca": "CCA",
    }  # fmt: skip
    notes = {  # what BC and the timing score measure, one line each
        "bc": "how near the beats lie to the speech onsets; more beats alone raise it",
        "timing": f"z against the motion shifted in time, gain {standard.get('timing_gain', float('nan')):.3g}; "
        "about 0 when the beats ignore the speech's f0 accents",
    }
    lines += [
        f"{label:<20}{standard[key]:.4g}" + (f"  ({notes[key]})" if key in notes else "")
        for key, label in names.items()
        if key in standard
    ]
    lines.append(
        f"FGD extractor       {standard.get('fgd_extractor')} (trained on {result['fgd_reference']})"
    )
    return "\n".join(lines)


# Bad input: one line, exit status 2 (Hydra's own errors are 1).
app = command_app("score", score_command, (ValueError, OSError), 2, "no scores written")


def main(argv=None) -> int:
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
