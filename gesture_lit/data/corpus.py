"""Corpora: where the paired speech (WAV) and motion (BVH) files are, and how they split.

A corpus only lists files; extracting features from them is `gesture_lit.data.prepare`'s job.

- `TakeuchiCorpus`: the paper's corpus layout, `speech/audioN.wav` + `motion/gestureN.bvh`, with its split:
  train = ids 20 to 1091, test = even ids 1092 to 1182, dev = odd ids 1093 to 1181.
- `FolderCorpus`: any folder of paired `<name>.wav` + `<name>.bvh` (searched recursively, or in the named
  speech and motion subfolders), split by list files or by a seeded ratio; the public corpora's layouts are
  options of it (conf/data/genea2020.yaml, genea2022.yaml, beat.yaml, zeggs.yaml), each with its motion frame rate checked.
- `SyntheticCorpus`: the embedded default; generated on first use in the Takeuchi layout, then read as one.
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesture_lit.data.bvh import read_frame_rate
from gesture_lit.data.synthetic import generate_corpus
from gesture_lit.infra.atomic import file_lock

log = logging.getLogger(__name__)

TRAIN_IDS = range(20, 1092)
TEST_IDS = range(1092, 1183, 2)
DEV_IDS = range(1093, 1182, 2)


@dataclass(frozen=True)
class Utterance:
    """One recording: a speech file and the motion captured with it; with `end_s`, the piece of them from
    `start_s` to `end_s` seconds (a long take cut into utterances, `gesture_lit.data.segment`)."""

    name: str
    wav: Path
    bvh: Path
    start_s: float = 0.0
    end_s: float | None = None


@dataclass
class CorpusSplits:
    """The utterances of each split, plus what was left out and why (one line each)."""

    train: list[Utterance]
    dev: list[Utterance]
    test: list[Utterance]
    skipped: list[str] = field(default_factory=list)

    def __getitem__(self, split: str) -> list[Utterance]:
        if split not in ("train", "dev", "test"):
            raise KeyError(f"unknown split {split!r}; expected train, dev or test")
        return getattr(self, split)

    def summary(self) -> str:
        text = f"{len(self.train)} train, {len(self.dev)} dev, {len(self.test)} test utterances"
        if self.skipped:
            text += f"; {len(self.skipped)} skipped"
        return text


def _require_dir(root: Path, what: str) -> Path:
    root = Path(root).expanduser()
    if not root.is_dir():
        raise FileNotFoundError(f"{what} folder not found: {root}")
    return root


class TakeuchiCorpus:
    """The paper's corpus (Takeuchi et al.): `root/speech/audioN.wav` and `root/motion/gestureN.bvh`.

    Ids present in only one of the two folders are skipped and reported; ids outside the three split ranges
    are ignored (and reported).
    """

    def __init__(self, root: str | Path):
        self.root = Path(root).expanduser()

    def splits(self) -> CorpusSplits:
        root = _require_dir(self.root, "takeuchi corpus")
        speech = _ids_in(root / "speech", r"audio(\d+)\.wav")
        motion = _ids_in(root / "motion", r"gesture(\d+)\.bvh")
        skipped = [f"id {i}: {root / 'speech' / f'audio{i}.wav'} has no motion file" for i in speech - motion]
        skipped += [
            f"id {i}: {root / 'motion' / f'gesture{i}.bvh'} has no speech file" for i in motion - speech
        ]
        paired = speech & motion
        outside = sorted(i for i in paired if i not in TRAIN_IDS and i not in TEST_IDS and i not in DEV_IDS)
        skipped += [f"id {i}: outside the train/dev/test id ranges" for i in outside]

        def pick(ids: range) -> list[Utterance]:
            return [
                Utterance(str(i), root / "speech" / f"audio{i}.wav", root / "motion" / f"gesture{i}.bvh")
                for i in ids
                if i in paired
            ]

        result = CorpusSplits(pick(TRAIN_IDS), pick(DEV_IDS), pick(TEST_IDS), sorted(skipped))
        if not (result.train and result.dev and result.test):
            raise ValueError(f"takeuchi corpus at {root} has an empty split: {result.summary()}")
        for line in result.skipped:
            log.warning("takeuchi corpus: skipped %s", line)
        return result


def _ids_in(folder: Path, pattern: str) -> set[int]:
    _require_dir(folder, "corpus")
    regex = re.compile(pattern)
    return {int(m.group(1)) for p in folder.iterdir() if (m := regex.fullmatch(p.name))}


class FolderCorpus:
    """Any folder of paired `<name>.wav` + `<name>.bvh` files (searched recursively; names must be unique).

    speech_dir, motion_dir: subfolders of `root` holding the WAV and the BVH files (searched recursively;
        e.g. GENEA's `Audio` and `Motion`); None searches all of `root`.
    motion_fps: the corpus's BVH frame rate: a file at another rate is an error naming it (read from the
        header); None accepts any rate (every file is resampled to the model's rate anyway).

    Split either by list files (one name per line, `#` comments allowed) or, where a list is not given, by a
    seeded random ratio of the remaining names (at least one name for a positive ratio while one is left to
    train on).
    """

    def __init__(
        self,
        root: str | Path,
        train_list: str | Path | None = None,
        dev_list: str | Path | None = None,
        test_list: str | Path | None = None,
        dev_ratio: float = 0.1,
        test_ratio: float = 0.1,
        seed: int = 0,
        speech_dir: str | None = None,
        motion_dir: str | None = None,
        motion_fps: float | None = None,
    ):
        if not (0 <= dev_ratio < 1 and 0 <= test_ratio < 1 and dev_ratio + test_ratio < 1):
            raise ValueError(
                f"dev_ratio ({dev_ratio}) and test_ratio ({test_ratio}) must be in [0, 1), sum < 1"
            )
        self.root = Path(root).expanduser()
        self.lists = {"train": train_list, "dev": dev_list, "test": test_list}
        self.ratios = {"dev": dev_ratio, "test": test_ratio}
        self.seed = seed
        self.speech_dir, self.motion_dir, self.motion_fps = speech_dir, motion_dir, motion_fps

    def splits(self) -> CorpusSplits:
        root = _require_dir(self.root, "folder corpus")
        wavs = _files_by_stem(_require_dir(root / (self.speech_dir or ""), "speech"), ".wav")
        bvhs = _files_by_stem(_require_dir(root / (self.motion_dir or ""), "motion"), ".bvh")
        if self.motion_fps is not None:
            for path in bvhs.values():
                fps = read_frame_rate(path)
                if abs(fps - self.motion_fps) > 1e-3 * self.motion_fps:
                    raise ValueError(
                        f"{path}: {fps:.6g} fps, but this corpus's motion is {self.motion_fps:g} fps "
                        "(data.corpus.motion_fps; null accepts any rate)"
                    )
        skipped = [f"{wavs[n]}: no matching .bvh" for n in sorted(wavs.keys() - bvhs.keys())]
        skipped += [f"{bvhs[n]}: no matching .wav" for n in sorted(bvhs.keys() - wavs.keys())]
        for line in skipped:
            log.warning("folder corpus: skipped %s", line)
        names = sorted(wavs.keys() & bvhs.keys())
        if not names:
            raise ValueError(f"folder corpus at {root} has no paired <name>.wav + <name>.bvh files")

        assigned: dict[str, list[str]] = {}
        for split, list_file in self.lists.items():
            if list_file is not None:
                listed = _read_list(Path(list_file))
                missing = [n for n in listed if n not in wavs or n not in bvhs]
                if missing:
                    raise ValueError(f"{list_file}: names without a paired .wav + .bvh: {missing[:5]}")
                assigned[split] = listed
        taken = {n for listed in assigned.values() for n in listed}
        rest = [n for n in names if n not in taken]
        rng = np.random.default_rng(self.seed)
        rest = [rest[i] for i in rng.permutation(len(rest))]
        for split in ("test", "dev"):
            if split not in assigned:
                # A positive ratio gets at least one name, as long as one is left to train on (two long takes:
                # one trains, one tests); test is served first.
                count = int(round(self.ratios[split] * len(names)))
                if self.ratios[split] > 0:
                    count = min(max(count, 1), len(rest) - 1)
                count = max(count, 0)
                assigned[split], rest = sorted(rest[:count]), rest[count:]
        assigned.setdefault("train", sorted(rest))

        def utterances(split: str) -> list[Utterance]:
            return [Utterance(n, wavs[n], bvhs[n]) for n in assigned[split]]

        result = CorpusSplits(utterances("train"), utterances("dev"), utterances("test"), skipped)
        if not result.train:
            raise ValueError(f"folder corpus at {root}: the train split is empty ({result.summary()})")
        return result


def _files_by_stem(root: Path, suffix: str) -> dict[str, Path]:
    found: dict[str, Path] = {}
    for path in sorted(root.rglob(f"*{suffix}")):
        if path.stem in found:
            raise ValueError(f"folder corpus: name {path.stem!r} occurs twice: {found[path.stem]} and {path}")
        found[path.stem] = path
    return found


def _read_list(path: Path) -> list[str]:
    if not path.is_file():
        raise FileNotFoundError(f"split list file not found: {path}")
    lines = (line.split("#", 1)[0].strip() for line in path.read_text().splitlines())
    return [line for line in lines if line]


class SyntheticCorpus:
    """The embedded default corpus (`gesture_lit.data.synthetic`): generated on first use.

    The arguments are those of `generate_corpus`. The files go to `root/<digest of the arguments>/`, so corpora
    of different sizes or seeds live side by side and a second use with the same arguments reuses the files.
    """

    def __init__(
        self,
        root: str | Path,
        n_train: int = 1000,
        n_dev: int = 45,
        n_test: int = 46,
        seed: int = 0,
        min_duration_s: float = 4.0,
        max_duration_s: float = 12.0,
        sample_rate: int = 22050,
        motion_fps: tuple[int, ...] = (24, 100),
        mode_probs: dict[str, float] | None = None,
        f0_base_range_hz: tuple[float, float] = (85.0, 230.0),
        gain_range_db: tuple[float, float] = (-6.0, 3.0),
        version: int = 3,
        duration_distribution: str = "uniform",
    ):
        self.options = dict(
            n_train=n_train,
            n_dev=n_dev,
            n_test=n_test,
            seed=seed,
            min_duration_s=min_duration_s,
            max_duration_s=max_duration_s,
            sample_rate=sample_rate,
            motion_fps=tuple(motion_fps),
            mode_probs=dict(mode_probs) if mode_probs else None,
            f0_base_range_hz=[float(v) for v in f0_base_range_hz],
            gain_range_db=[float(v) for v in gain_range_db],
        )
        if int(version) != 2:  # version 2's options keep their old form, and so its folder name
            self.options.update(version=int(version), duration_distribution=str(duration_distribution))
        elif duration_distribution != "uniform":
            raise ValueError(
                f"duration_distribution={duration_distribution!r} needs version 3 (version 2: uniform)"
            )
        digest = hashlib.sha256(json.dumps(self.options, sort_keys=True).encode()).hexdigest()[:12]
        self.root = Path(root).expanduser() / f"seed{seed}-{digest}"

    def splits(self) -> CorpusSplits:

        # Parallel sweep jobs on a fresh cache would each build the corpus and move their copy over another's
        # while that one reads it; under the lock the first builds it and the others find it complete.
        with file_lock(self.root.parent / f"{self.root.name}.lock"):
            generate_corpus(self.root, **{"version": 2, **self.options})  # no version: 2
        return TakeuchiCorpus(self.root).splits()

    def plan_path(self, utterance: Utterance) -> Path:
        """The JSON plan (phrases, accents, drawn modes) written beside an utterance's BVH file."""
        return utterance.bvh.with_suffix(".json")
