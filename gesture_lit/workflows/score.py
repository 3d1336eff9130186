"""Score any system's motion against a corpus, exactly as Table 1 scores a model: a Hydra app on
`conf/score.yaml`.

    python -m gesture_lit.commands.score generated=<folder or file> real=<folder> [reference=<extractor .pt or
                                     folder>] [split=test] [out=<scores.json>]
    python -m gesture_lit.commands.score --help          # every setting, with its value

generated: `.npy` ((T, 3 J) positions of `joints`, file units, at `fps`) or `.bvh` files (forward kinematics of
    the joints named `joints`, translation channels ignored, resampled to `fps`, as the data pipeline does).
    `skeleton=<map>` (conf/skeletons.yaml) names the joints instead, or `skeleton=auto`: the first map whose
    11 names are all nodes of the first real BVH (as train.py's data.skeleton=auto).
    A file's stem names its utterance; `<stem>_sample<k>` files are samples k of one utterance (what
    generate.py writes), scored as generation seeds (the KDE and every metric averaged over them).
real: a folder of paired `<stem>.wav` + `<stem>.bvh` (or `.npy`) files, or a corpus in the paper's layout
    (`speech/audioN.wav` + `motion/gestureN.bvh`, named audioN, the stem generate.py gives its outputs; the
    split `split` of it). With a WAV, a .bvh pair goes through the training pipeline itself
    (`gesture_lit.data.prepare.extract_utterance`: the same positions, the same speech features) and a .npy
    pair gets the WAV's prosody (`gesture_lit.data.features.extract_prosody`, cut with the motion to the
    shorter as the pipeline cuts them); the speech energy gives beat consistency and the f0 the timing score's
    accents. Without a WAV for every utterance, BC and timing are left out (and the scorer says so).
reference: the FGD extractor: a `.pt` file of `.cache/fgd/` (the one a run used is named in its metrics.json,
    "fgd_extractor"), or a folder of training motion (paired folder or paper layout: its train split) to train
    one on (cached); null trains it on the real motions themselves (a yardstick fitted to what it measures:
    prefer the corpus's training motion).

Every generated file must pair with a real utterance and every real utterance with generated motion; the
joint sets must agree; a generated and a real motion whose durations differ by more than
`align_tolerance_s` (a frame-rate mismatch, most often) are an error; each error is one line naming the
file. The scores are `gesture_lit.eval.evaluate.score_samples`'s: KDE log-likelihood (the paper's protocol),
noise spread, bone-length error, speed-histogram Hellinger distances, dynamics, diversity, on the embedded
corpus mode coverage and speech timing, and "gesture_metrics" (FGD, BC, the timing score, L1 diversity, CCA).
They are printed (BC: how near the motion's beats lie to the speech onsets, which more beats alone raise;
Timing: whether the wrists' beats lie nearer the f0 accents at the true offset than with the motion shifted
within each utterance, a z-score about 0 for motion that ignores the speech, `gesture_lit.eval.synchrony`)
and written as JSON to `out`. Exit status: 0, 2 for bad input (one line `score: <message>`), see
`gesture_lit.commands.runner`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesture_lit.data.bvh import load_bvh, resample
from gesture_lit.data.corpus import TakeuchiCorpus, Utterance
from gesture_lit.data.features import align, extract_prosody
from gesture_lit.data.prepare import FeatureSettings, extract_utterance
from gesture_lit.data.skeleton import (
    UPPER_BODY_CHAINS,
    joint_parents,
    joint_roles,
    reference_link_lengths,
)
from gesture_lit.infra.checks import load_numbers

SAMPLE_SUFFIX = re.compile(r"(.+)_sample(\d+)")
MOTION_SUFFIXES = (".bvh", ".npy")


# The longest motion a scored file may hold: 24 hours at 20 fps and 33 values are 0.46 GB of float64 positions.
MAX_MOTION_HOURS = 24


class ScoreError(ValueError):
    """Bad input to the scorer; the message names the file."""


# ----------------------------------------------------------------------------------------------------------
# Reading motion


def read_motion(path: Path, settings: FeatureSettings) -> np.ndarray:
    """(T, 3 J) positions of `settings.joints` at `settings.fps` from a .npy or .bvh file (file units)."""
    n_values = 3 * len(settings.joints)
    if path.suffix.lower() == ".npy":
        try:
            positions = load_numbers(path)
        except ValueError as error:
            raise ScoreError(str(error)) from None
        if positions.ndim == 3 and positions.shape[1:] == (len(settings.joints), 3):
            positions = positions.reshape(len(positions), -1)
        if positions.ndim != 2 or positions.shape[1] != n_values:
            raise ScoreError(
                f"{path}: array of shape {positions.shape}, expected (T, {n_values}): a different joint set "
                f"than the {len(settings.joints)} joints {', '.join(settings.joints)}"
            )
        positions = positions.astype(np.float64)
    elif path.suffix.lower() == ".bvh":
        bvh = load_bvh(path)  # ValueErrors name the file and line
        missing = [name for name in settings.joints if name not in bvh.joint_names]
        if missing:
            raise ScoreError(f"{path}: a different joint set: no joint named {missing}")
        if bvh.n_frames == 0:
            raise ScoreError(f"{path}: the BVH file has no frames")
        hours = (bvh.n_frames - 1) * bvh.frame_time / 3600
        if hours > MAX_MOTION_HOURS:  # checked before resampling allocates it at settings.fps
            raise ScoreError(
                f"{path}: {bvh.n_frames} frames at Frame Time {bvh.frame_time:g} s last {hours:.3g} hours, over "
                f"the {MAX_MOTION_HOURS} hours a motion file may hold"
            )
        positions = bvh.positions(translation_channels=settings.translation_channels)[
            :, bvh.index(settings.joints)
        ]
        positions = resample(positions, bvh.fps, settings.fps, settings.resample_method)
        positions = positions.reshape(len(positions), -1).astype(np.float64)
    else:
        raise ScoreError(f"{path}: unknown motion file type {path.suffix!r} (expected .npy or .bvh)")
    if len(positions) < 2 or not np.isfinite(positions).all():
        raise ScoreError(f"{path}: {len(positions)} frame(s) or non-finite positions")
    return positions


def _motion_files(folder: Path, suffixes=MOTION_SUFFIXES) -> dict[str, Path]:
    """stem -> file of the motion files (`suffixes`) under `folder`; a stem twice is an error naming both."""
    found: dict[str, Path] = {}
    for path in sorted(p for p in folder.rglob("*") if p.suffix.lower() in suffixes and p.is_file()):
        if path.stem in found:
            raise ScoreError(f"{path}: a second motion file named {path.stem!r} (first {found[path.stem]})")
        found[path.stem] = path
    return found


@dataclass
class RealUtterance:
    """A real utterance of the scored corpus: its name, files and what the pipeline made of them."""

    name: str
    motion_path: Path
    wav: Path | None
    motion: np.ndarray  # (T, 3 J) file units
    speech: np.ndarray | None  # (T, 6) the prosody (energy in column 0, f0 in column 3), None without a WAV


def list_real(root: Path, split: str) -> list[tuple[str, Path, Path | None]]:
    """(name, motion file, WAV or None) of a paired folder, or of a paper-layout corpus's `split`."""
    if not root.is_dir():
        raise ScoreError(f"{root}: the real motion folder does not exist")
    if (root / "speech").is_dir() and (root / "motion").is_dir():
        try:
            splits = TakeuchiCorpus(root).splits()
        except (ValueError, FileNotFoundError) as error:
            raise ScoreError(str(error)) from None
        chosen = [u for s in ("train", "dev", "test") for u in splits[s]] if split == "all" else splits[split]
        return [(u.wav.stem, u.bvh, u.wav) for u in chosen]
    motions = _motion_files(root)
    if not motions:
        raise ScoreError(f"{root}: no .bvh or .npy motion file in it")
    return [(stem, path, path.with_suffix(".wav") if path.with_suffix(".wav").is_file() else None)
            for stem, path in motions.items()]  # fmt: skip


def load_real(root: Path, split: str, settings: FeatureSettings) -> list[RealUtterance]:
    """The real utterances of `root` (`list_real`), each with its motion and, where it has a WAV, its
    prosody at the motion's frames (see the module docstring)."""
    real = []
    for name, motion_path, wav in list_real(root, split):
        if wav is not None and motion_path.suffix.lower() == ".bvh":
            features = extract_utterance(Utterance(name, wav, motion_path), settings)
            motion, speech = features["motion"].astype(np.float64), features["speech"].astype(np.float64)
        elif wav is not None:  # .npy positions beside a WAV: the WAV's prosody, cut as the pipeline cuts
            prosody = extract_prosody(wav, settings.fps)
            speech, motion = align(
                prosody, read_motion(motion_path, settings), settings.fps, settings.align_tolerance_s,
                str(wav), str(motion_path),
            )  # fmt: skip
            speech = speech.astype(np.float64)
        else:
            motion, speech = read_motion(motion_path, settings), None
        real.append(RealUtterance(name, motion_path, wav, motion, speech))
    return real


def load_generated(
    source: Path, names: set[str], settings: FeatureSettings, suffixes=MOTION_SUFFIXES
) -> dict[int, dict[str, tuple]]:
    """sample index -> utterance name -> (motion (T, 3 J), its file), from a folder (its files of
    `suffixes`) or one file."""
    if source.is_file():
        files = {source.stem: source}
    elif source.is_dir():
        files = _motion_files(source, suffixes)
    else:
        raise ScoreError(f"{source}: the generated motion file or folder does not exist")
    if not files:
        raise ScoreError(f"{source}: no .bvh or .npy motion file in it")
    samples: dict[int, dict[str, tuple]] = {}
    for stem, path in files.items():
        match = SAMPLE_SUFFIX.fullmatch(stem)
        name, k = (match.group(1), int(match.group(2))) if match and stem not in names else (stem, 0)
        if name not in names:
            raise ScoreError(
                f"{path}: no real utterance named {name!r} to pair it with (real: {sorted(names)[:5]}...)"
            )
        samples.setdefault(k, {})[name] = (read_motion(path, settings), path)
    for k, by_name in sorted(samples.items()):
        missing = sorted(names - set(by_name))
        if missing:
            example = next(iter(by_name.values()))[1]
            raise ScoreError(
                f"{example.parent}: sample {k} has no generated motion for the real utterance(s) {missing[:5]}"
            )
    return samples


# ----------------------------------------------------------------------------------------------------------
# The stand-in data module that `score_samples` reads


class ScoredCorpus:
    """What `gesture_lit.eval.evaluate.score_samples` reads of a data module, for a scored folder: settings,
    the links between joints, reference bone lengths, the split's utterances (for the embedded corpus's
    plans beside the BVH files) and features (the prosody, for beat consistency and timing)."""

    def __init__(self, real: list[RealUtterance], settings: FeatureSettings, parents: list[int]):
        self.settings = settings
        self.parents = parents
        self._real = real
        self.splits = {"test": [Utterance(u.name, u.wav or u.motion_path, u.motion_path) for u in real]}
        self.features = {"test": [{"motion": u.motion, "speech": u.speech} for u in real]}

    def reference_link_lengths(self):
        return reference_link_lengths([u.motion for u in self._real], self.parents)


def chain_parents(joint_names) -> list[int]:
    """Each joint's parent along `UPPER_BODY_CHAINS` (-1 for a chain's first joint not reached otherwise)."""
    names = list(joint_names)
    parents = [-1] * len(names)
    for chain in UPPER_BODY_CHAINS:
        for a, b in zip(chain[:-1], chain[1:]):
            if a in names and b in names:
                parents[names.index(b)] = names.index(a)
    return parents


def skeleton_parents(real: list[RealUtterance], joints) -> list[int]:
    """The links between the joints from the first real BVH's hierarchy, or the upper-body chains."""
    for u in real:
        if u.motion_path.suffix.lower() == ".bvh":
            return joint_parents(load_bvh(u.motion_path), joints)
    return chain_parents(joint_roles(joints))


def align_pairs(
    samples, real: list[RealUtterance], tolerance_s: float, fps: float
) -> dict[int, list[np.ndarray]]:
    """Each sample's motions in `real`'s order, cut with their real motion to the shorter; a duration
    mismatch above `tolerance_s` is an error naming both files."""
    aligned = {}
    for k, by_name in sorted(samples.items()):
        aligned[k] = []
        for u in real:
            motion, path = by_name[u.name]
            if abs(len(motion) - len(u.motion)) > tolerance_s * fps:
                raise ScoreError(
                    f"{path}: {len(motion)} frames ({len(motion) / fps:.2f} s at {fps:g} fps) against "
                    f"{len(u.motion)} ({len(u.motion) / fps:.2f} s) of {u.motion_path}: a frame-rate "
                    f"mismatch? (more than {tolerance_s:g} s apart; set fps= for .npy files)"
                )
            aligned[k].append(motion)
    for i, u in enumerate(real):  # one length per utterance for every sample, real included
        length = min([len(u.motion)] + [len(aligned[k][i]) for k in aligned])
        u.motion = u.motion[:length]
        if u.speech is not None:
            u.speech = u.speech[:length]
        for k in aligned:
            aligned[k][i] = aligned[k][i][:length]
    return aligned
