"""Speech a model has not seen: how much of a recording's features lie outside the training speech's range.

A model learns its speech-to-motion map on the range of its training speech; its scaler for the speech
features (`MinMaxScaler`, in the checkpoint) holds that range, the min and max over the training split.
`generate.py` prints one warning per WAV where more than `coverage_warning` (conf/generate.yaml) of any
feature's frames lie outside it (`coverage_warning`). From the command line, the fractions per recording and
feature against a checkpoint (default: the shipped model):

    python -m gesture_lit.commands.coverage audio=<wav or folder of wavs> [ckpt=<run folder or .ckpt>]
    python -m gesture_lit.commands.coverage --help
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from gesture_lit.data.features import PROSODY_COLUMNS
from gesture_lit.workflows.checkpoint import load_run
from gesture_lit.workflows.inference import speech_features


def outside_range_fractions(frames: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Per column of `frames` (T, D), the fraction of its T frames below `low` or above `high` (D,) each:
    with the training features' min and max, how much of a recording lies where the model saw no speech.
    A value equal to a bound is inside (the floors of f0 and energy, 0, are reached by every corpus)."""
    frames = np.asarray(frames, dtype=np.float64)
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    if frames.ndim != 2 or frames.shape[1] != len(low) or len(high) != len(low):
        raise ValueError(f"frames {frames.shape} do not fit ranges of {len(low)} and {len(high)} columns")
    if len(frames) == 0:
        return np.zeros(len(low))
    return ((frames < low) | (frames > high)).mean(axis=0)


def feature_columns(key: str, width: int) -> list[str]:
    """Names of the `width` columns of the features under `key`: "speech" the 6 prosodic features
    (`PROSODY_COLUMNS`), "mfcc" c0, c1, ..."""
    if key == "speech" and width == len(PROSODY_COLUMNS):
        return list(PROSODY_COLUMNS)
    prefix = "c" if key == "mfcc" else f"{key} "
    return [f"{prefix}{k}" for k in range(width)]


def coverage_warning(wav: Path, frames: np.ndarray, scaler, key: str, limit: float | None) -> str | None:
    """The warning line for `wav` where more than `limit` (a fraction) of the frames of any column of its
    features `frames` (under `key`, in their own units) lie outside the training range the run's scaler for
    them was fitted on (its data_min / data_max: the training split's min and max); None where none does or
    `limit` is None."""
    if limit is None:
        return None
    fractions = outside_range_fractions(frames, scaler.data_min, scaler.data_max)
    names = feature_columns(key, len(fractions))
    over = [f"{name} {100 * f:.1f} % of frames" for name, f in zip(names, fractions) if f > limit]
    if not over:
        return None
    return (
        f"generate: warning: {wav}: speech outside the model's training range (more than {100 * limit:g} % of "
        f"a feature's frames, coverage_warning={limit:g}): {', '.join(over)}; the motion may be still or odd"
    )


class Coverage(NamedTuple):
    """One recording's features against a training range, per feature (column name -> value)."""

    frames: int  # the recording's frames
    outside: dict[str, float]  # fraction of its frames outside the range
    beyond: dict[str, float]  # how far its values reach past the range, in widths of the range (0: inside)


def coverage(frames: np.ndarray, low: np.ndarray, high: np.ndarray, names: list[str]) -> Coverage:
    """`outside_range_fractions` of `frames` (T, D) and how far past [low, high] (D,) they reach: the
    largest distance below low or above high, divided by high - low."""
    frames = np.asarray(frames, dtype=np.float64)
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    past = np.maximum(np.maximum(low - frames.min(axis=0), frames.max(axis=0) - high), 0.0)
    width = np.where(high - low > 0, high - low, 1.0)
    fractions = outside_range_fractions(frames, low, high)
    return Coverage(
        len(frames), dict(zip(names, fractions.tolist())), dict(zip(names, (past / width).tolist()))
    )


def measure(wavs: list[Path], checkpoint: Path) -> list[Coverage]:
    """`coverage` of each WAV's features (those the model reads) against the training range of the model
    at `checkpoint`."""
    model, config, scalers, _ = load_run(checkpoint)
    key = getattr(model, "speech_feature", "speech")
    low, high = scalers[key].data_min, scalers[key].data_max
    rows = []
    for wav in wavs:
        frames = speech_features(wav, config)[key]
        rows.append(coverage(frames, low, high, feature_columns(key, frames.shape[1])))
    return rows


def pooled(rows: list[Coverage]) -> Coverage:
    """The coverage of several recordings' frames together."""
    total = sum(row.frames for row in rows)
    names = list(rows[0].outside)
    outside = {name: sum(row.frames * row.outside[name] for row in rows) / total for name in names}
    return Coverage(total, outside, {name: max(row.beyond[name] for row in rows) for name in names})
