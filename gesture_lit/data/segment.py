"""Long takes cut into utterances: at speech pauses found from the intensity, or into fixed lengths.

Public corpora come as takes of 1-10 minutes; the models train and are scored on utterances. A take is cut
after its features are extracted (on the aligned arrays at the model frame rate, so speech and motion are cut
at the same frame) and after the corpus has split its takes, so the segments of one take stay in one split.

- `pause_bounds`: frames where the intensity stays `silence_db` below the take's loud level (its 95th
  percentile) for at least `min_pause_s` are pauses; the take is cut in the middle of each.
- `fixed_bounds`: consecutive pieces of `length_s`.
Both then merge every piece shorter than `min_utterance_s` into its neighbour (`merge_short`), so no segment
is shorter than that unless the whole take is. With pauses, a piece still longer than `max_utterance_s` (a
take that talks on without a pause that long, or the merging) is cut at its quietest moment, again and
again, until none is (`split_long`).
"""

from __future__ import annotations

import numpy as np

SEGMENT_METHODS = ("none", "pauses", "fixed")


def intensity_db(energy: np.ndarray) -> np.ndarray:
    """The prosody's energy column (max(log(dB) - 3, 0), `gesture_lit.data.features`) back to dB; frames at 0
    (20 dB or quieter) give 20 dB."""
    return np.exp(np.asarray(energy, dtype=np.float64) + 3.0)


def merge_short(bounds: list[tuple[int, int]], min_frames: int) -> list[tuple[int, int]]:
    """Consecutive (start, end) pieces with each one shorter than `min_frames` joined to the next (the last
    to the one before it)."""
    merged: list[tuple[int, int]] = []
    for start, end in bounds:
        if merged and merged[-1][1] - merged[-1][0] < min_frames:
            merged[-1] = (merged[-1][0], end)
        else:
            merged.append((start, end))
    if len(merged) > 1 and merged[-1][1] - merged[-1][0] < min_frames:
        last = merged.pop()
        merged[-1] = (merged[-1][0], last[1])
    return merged


# split_long: how much quieter (dB) a moment at the end of a piece's range must be than one in its middle
# to be cut at instead (a real pause is data.segment_silence_db, 25 dB, below the speech).
MIDDLE_PREFERENCE_DB = 6.0


def split_long(
    bounds: list[tuple[int, int]], level: np.ndarray, max_frames: int, min_frames: int
) -> list[tuple[int, int]]:
    """Each (start, end) piece longer than `max_frames` cut in two at its quietest frame (`level`, dB,
    averaged over a quarter of `min_frames` around each frame) that leaves both halves at least `min_frames`
    long, and the halves cut again, until every piece is at most `max_frames` (needs max_frames >= 2 *
    min_frames). A frame's level counts `MIDDLE_PREFERENCE_DB` more at the ends of that range than in its
    middle, so where nothing is quieter (speech at one level) the cut falls in the middle, not in a row of
    shortest pieces."""
    if max_frames < 2 * min_frames:
        raise ValueError(f"a longest piece of {max_frames} frames cannot hold two of at least {min_frames}")
    width = max(1, min_frames // 4)
    smooth = np.convolve(level, np.ones(width) / width, mode="same")
    pieces, stack = [], list(reversed(bounds))
    while stack:
        start, end = stack.pop()
        if end - start <= max_frames:
            pieces.append((start, end))
            continue
        low, high = start + min_frames, end - min_frames  # cut frames that keep both halves long enough
        offset = np.abs(np.arange(low, high + 1) - (low + high) / 2) / max(1.0, (high - low) / 2)
        cut = low + int(np.argmin(smooth[low : high + 1] + MIDDLE_PREFERENCE_DB * offset))
        stack += [(cut, end), (start, cut)]
    return pieces


def pause_bounds(
    energy: np.ndarray,
    fps: float,
    min_pause_s: float,
    min_utterance_s: float,
    silence_db: float,
    max_utterance_s: float | None = None,
) -> list[tuple[int, int]]:
    """(start, end) frames of the utterances of a take whose per-frame energy (the prosody's column 0) is
    `energy`: cut in the middle of every run of at least `min_pause_s` seconds quieter than the take's 95th
    percentile level minus `silence_db`, pieces shorter than `min_utterance_s` merged (`merge_short`), then
    pieces longer than `max_utterance_s` (None: no limit) cut at their quietest moments (`split_long`)."""
    level = intensity_db(energy)
    n = len(level)
    if n == 0:
        return []
    quiet = level < np.percentile(level, 95) - silence_db
    min_pause = max(1, int(round(min_pause_s * fps)))
    cuts, start = [], None
    for i, is_quiet in enumerate(np.append(quiet, False)):  # a loud sentinel closes a trailing pause
        if is_quiet and start is None:
            start = i
        elif not is_quiet and start is not None:
            if i - start >= min_pause and start > 0 and i < n:  # leading and trailing silence stay attached
                cuts.append((start + i) // 2)
            start = None
    edges = [0, *cuts, n]
    min_frames = int(round(min_utterance_s * fps))
    bounds = merge_short(list(zip(edges[:-1], edges[1:])), min_frames)
    if max_utterance_s is None:
        return bounds
    return split_long(bounds, level, int(round(max_utterance_s * fps)), min_frames)


def fixed_bounds(n_frames: int, fps: float, length_s: float, min_utterance_s: float) -> list[tuple[int, int]]:
    """(start, end) frames of consecutive `length_s` pieces of an `n_frames` take, a short rest merged."""
    length = max(1, int(round(length_s * fps)))
    bounds = [(s, min(s + length, n_frames)) for s in range(0, n_frames, length)]
    return merge_short(bounds, int(round(min_utterance_s * fps)))


def segment_bounds(
    item: dict[str, np.ndarray],
    method: str,
    fps: float,
    min_pause_s: float,
    min_utterance_s: float,
    silence_db: float,
    length_s: float,
    max_utterance_s: float | None = None,
) -> list[tuple[int, int]]:
    """The (start, end) frames of the utterances of one take's features (`method`: see `SEGMENT_METHODS`)."""
    n = len(item["motion"])
    if method == "none":
        return [(0, n)]
    if method == "pauses":
        energy = item["speech"][:n, 0]
        return pause_bounds(energy, fps, min_pause_s, min_utterance_s, silence_db, max_utterance_s)
    if method == "fixed":
        return fixed_bounds(n, fps, length_s, min_utterance_s)
    raise ValueError(f"data.segment must be one of {', '.join(SEGMENT_METHODS)}, got {method!r}")
