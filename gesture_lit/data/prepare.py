"""From an utterance's WAV + BVH files to aligned feature sequences at the model frame rate, with a cache.

`extract_utterance` runs the whole pipeline once: prosody and MFCCs with Parselmouth, the BVH through forward
kinematics, the upper-body joints selected by name, resampled to `fps`, and speech and motion cut to the
shorter. `FeatureCache` keeps the result in one `.npz` per utterance, under a key made of the source files'
content hash and the extraction settings, so a second run extracts nothing and a changed file or setting is
never served stale. Writes are atomic (temporary file, then rename): an interrupted run or two sweep jobs
writing at once never leave a corrupt entry behind.
"""

from __future__ import annotations

import hashlib
import json
import logging
import zipfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from gesture_lit.data.batches import ARRAY_KEYS
from gesture_lit.data.bvh import load_bvh, resample
from gesture_lit.data.corpus import Utterance
from gesture_lit.data.features import align, load_sound, mfcc_from_sound, prosody_from_sound
from gesture_lit.infra.atomic import atomic_open

log = logging.getLogger(__name__)

# Bump when the extraction code changes in a way that changes its output: old cache entries then miss.
PIPELINE_VERSION = 1


@dataclass(frozen=True)
class FeatureSettings:
    """Everything that determines an utterance's extracted features.

    fps: model frame rate (frames per second) of speech and motion.
    joints: names of the BVH nodes whose world positions form the pose, in output order (3 values each).
    resample_method: "interpolate" (time-based, any source rate) or "paper" (the original frame dropping).
    translation_channels: False ignores every position channel (root fixed at its OFFSET), as the paper does.
    align_tolerance_s: largest speech/motion duration mismatch (seconds) accepted before cutting to the shorter.
    n_mfcc: MFCC coefficients per frame (the deterministic baseline's input).
    """

    fps: float = 20.0
    joints: tuple[str, ...] = ()
    resample_method: str = "interpolate"
    translation_channels: bool = False
    align_tolerance_s: float = 1.0
    n_mfcc: int = 26

    def __post_init__(self):
        if not self.joints:
            raise ValueError("FeatureSettings.joints is empty: name the BVH joints that form the pose")
        object.__setattr__(self, "joints", tuple(self.joints))


def extract_utterance(utterance: Utterance, settings: FeatureSettings) -> dict[str, np.ndarray]:
    """Aligned features of one utterance.

    Returns float32 arrays with a common length T (frames at `settings.fps`): "speech" (T, 6) prosody,
    "mfcc" (T, n_mfcc), "motion" (T, 3 * len(joints)) world positions in BVH file units, joint-major
    (x, y, z of the first joint, then the second, ...).
    """
    sound = load_sound(utterance.wav)
    prosody = prosody_from_sound(sound, fps=settings.fps, name=str(utterance.wav))
    mfcc = mfcc_from_sound(sound, n_mfcc=settings.n_mfcc, fps=settings.fps, name=str(utterance.wav))
    n_speech = min(len(prosody), len(mfcc))
    speech = np.concatenate([prosody[:n_speech], mfcc[:n_speech]], axis=1)

    bvh = load_bvh(utterance.bvh)
    if bvh.n_frames == 0:
        raise ValueError(f"{utterance.bvh}: no motion frames ('Frames: 0')")
    positions = bvh.positions(translation_channels=settings.translation_channels)[
        :, bvh.index(settings.joints)
    ]
    # Finite in the file and in float64 is not enough: the features are float32 (max 3.4e38).
    out_of_range = ~(np.abs(positions) <= np.finfo(np.float32).max)  # inf and NaN included
    if out_of_range.any():
        frame, joint, _ = np.argwhere(out_of_range)[0]
        raise ValueError(
            f"{utterance.bvh}, frame {frame}: the position of {settings.joints[joint]!r} is not a finite "
            "float32 number (OFFSETs or position channels too large)"
        )
    positions = resample(positions, bvh.fps, settings.fps, method=settings.resample_method)
    motion = positions.reshape(len(positions), -1)

    speech, motion = align(
        speech,
        motion,
        fps=settings.fps,
        tolerance_s=settings.align_tolerance_s,
        speech_name=str(utterance.wav),
        motion_name=str(utterance.bvh),
    )
    return {
        "speech": speech[:, :6].astype(np.float32),
        "mfcc": speech[:, 6:].astype(np.float32),
        "motion": motion.astype(np.float32),
    }


def feature_problem(arrays: dict[str, np.ndarray], settings: FeatureSettings | None = None) -> str | None:
    """Why `arrays` are not one utterance's features (None when they are): every array 2-D, floating point,
    finite, with one common number of frames T >= 1; with `settings`, "speech" (T, 6), "mfcc" (T, n_mfcc)
    and "motion" (T, 3 * len(joints))."""
    columns = {}
    if settings is not None:
        columns = {"speech": 6, "mfcc": settings.n_mfcc, "motion": 3 * len(settings.joints)}
    lengths = set()
    for name in ARRAY_KEYS:
        values = arrays[name]
        if values.ndim != 2 or not np.issubdtype(values.dtype, np.floating):
            return f"{name} is {values.dtype} of shape {values.shape}, expected 2-D floating point"
        if name in columns and values.shape[1] != columns[name]:
            return f"{name} has {values.shape[1]} columns, expected {columns[name]}"
        if not np.isfinite(values).all():
            return f"{name} is not finite (first at frame {int(np.argwhere(~np.isfinite(values))[0, 0])})"
        lengths.add(len(values))
    if len(lengths) != 1 or 0 in lengths:
        return f"frame counts {sorted(lengths)} differ or are 0"
    return None


def _file_digest(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class FeatureCache:
    """One `.npz` per (source files' content, settings) under `root`."""

    def __init__(self, root: str | Path):
        self.root = Path(root).expanduser()

    def key(self, utterance: Utterance, settings: FeatureSettings) -> str:
        description = {
            "wav": _file_digest(utterance.wav),
            "bvh": _file_digest(utterance.bvh),
            "settings": asdict(settings),
            "pipeline_version": PIPELINE_VERSION,
        }
        return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()[:32]

    def path(self, key: str) -> Path:
        return self.root / f"{key}.npz"

    def load(self, key: str, settings: FeatureSettings | None = None) -> dict[str, np.ndarray] | None:
        """The cached arrays, or None when absent, unreadable or not valid features (`feature_problem`,
        shapes checked against `settings` where given): such an entry is reported in one line and removed,
        so the utterance is extracted again."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in ARRAY_KEYS}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:
            log.warning("feature cache: ignoring unreadable entry %s (%s)", path, error)
            path.unlink(missing_ok=True)
            return None
        problem = feature_problem(arrays, settings)
        if problem is not None:
            log.warning("feature cache: ignoring bad entry %s (%s); extracting again", path, problem)
            path.unlink(missing_ok=True)
            return None
        return arrays

    def save(self, key: str, arrays: dict[str, np.ndarray]) -> Path:
        """Write atomically: a temporary file in the same folder, flushed, then renamed over the final name."""
        final = self.path(key)
        with atomic_open(final, "wb") as handle:
            np.savez(handle, **{k: arrays[k] for k in ARRAY_KEYS})
        return final


def load_features(
    utterances: Sequence[Utterance],
    settings: FeatureSettings,
    cache: FeatureCache | None = None,
    progress: bool = True,
    description: str = "extracting features",
) -> tuple[list[dict[str, np.ndarray]], int]:
    """Features of each utterance (see `extract_utterance`), from the cache where possible.

    Returns the list of feature dicts (in the order given) and the number of utterances actually extracted.
    """
    results: list[dict[str, np.ndarray]] = []
    extracted = 0
    bar = tqdm(utterances, desc=description, unit="file", disable=not progress or len(utterances) < 2)
    for utterance in bar:
        key = cache.key(utterance, settings) if cache is not None else None
        arrays = cache.load(key, settings) if cache is not None else None
        if arrays is None:
            arrays = extract_utterance(utterance, settings)
            extracted += 1
            if cache is not None:
                cache.save(key, arrays)
        results.append(arrays)
    return results, extracted
