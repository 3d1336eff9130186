"""Speech timing on the embedded corpus: does the gesture happen when, in the speech, it should?

The pooled-frame KDE cannot see speech: real motion assigned to the wrong utterances scores as well as the
corpus's own sampler. These two measures use the corpus's truth (the plan beside each file, see
`gesture_lit.data.corpus_truth`) and the documented wrist-height rule, on positions in cm, y up:

- **phrase agreement**: the fraction of frames on which "some hand is active" (its wrist height above its
  shoulder, ``Hand.y - Arm.y``, exceeds ``ACTIVE_WRIST_HEIGHT``) agrees with "the frame lies inside a phrase".
  The true motion raises the hands in the pause before a phrase and lowers them by the middle of the next
  pause, so even it does not score 1.
- **beat error**: for every accented syllable inside a phrase, the time (s) from the accent to the nearest
  local maximum of the higher hand's wrist height within ``BEAT_WINDOW_S``; ``BEAT_WINDOW_S`` where there is
  none. Beat strokes culminate on the accent's vowel centre, so the true motion scores near 0.

Higher phrase agreement and lower beat error are better; the true sampler and real motion assigned to the
wrong speech (Table 1's "True sampler" and "Mismatched real motion" rows) bracket what a model can reach.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gesture_lit.data.corpus_truth import ACTIVE_WRIST_HEIGHT, phrase_intervals, wrist_heights
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS

BEAT_WINDOW_S = 0.4  # seconds either side of an accent searched for its stroke; also the error if none


def phrase_agreement(poses: np.ndarray, plan: dict, fps: float, joint_names: Sequence[str]) -> float:
    """Fraction of frames where "a hand is active" equals "inside a phrase" (see the module docstring)."""
    heights = wrist_heights(poses, joint_names)
    t = np.arange(len(heights)) / fps
    inside = np.zeros(len(t), dtype=bool)
    for start, end in phrase_intervals(plan):
        inside |= (t >= start) & (t <= end)
    active = (heights > ACTIVE_WRIST_HEIGHT).any(axis=1)
    return float(np.mean(active == inside))


def beat_errors(poses: np.ndarray, plan: dict, fps: float, joint_names: Sequence[str]) -> list[float]:
    """Per accented syllable inside a phrase: seconds to the nearest wrist-height peak (capped)."""
    heights = wrist_heights(poses, joint_names)
    n = len(heights)
    errors = []
    for phrase in plan["phrases"]:
        for syllable in phrase["syllables"]:
            if not syllable["accented"]:
                continue
            accent = float(syllable["nucleus_s"])
            frame = int(round(accent * fps))
            if not 0 <= frame < n:
                continue
            height = heights[:, int(np.argmax(heights[frame]))]
            lo, hi = (
                max(1, int(np.floor((accent - BEAT_WINDOW_S) * fps))),
                min(n - 2, int(np.ceil((accent + BEAT_WINDOW_S) * fps))),
            )
            frames = np.arange(lo, hi + 1)
            peaks = frames[(height[frames] > height[frames - 1]) & (height[frames] >= height[frames + 1])]
            if len(peaks):
                errors.append(float(min(np.min(np.abs(peaks / fps - accent)), BEAT_WINDOW_S)))
            else:
                errors.append(BEAT_WINDOW_S)
    return errors


def speech_timing(
    motions: Sequence[np.ndarray],
    plans: Sequence[dict],
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
) -> dict[str, float]:
    """Phrase agreement (mean over utterances) and beat error (mean over accents, s) of `motions[i]`
    answering the speech of `plans[i]`."""
    if len(motions) != len(plans):
        raise ValueError(f"{len(motions)} motions for {len(plans)} plans; expected one per plan")
    agreement = [phrase_agreement(m, p, fps, joint_names) for m, p in zip(motions, plans)]
    errors = [e for m, p in zip(motions, plans) for e in beat_errors(m, p, fps, joint_names)]
    return {
        "phrase_agreement": float(np.mean(agreement)),
        "beat_error_s": float(np.mean(errors)) if errors else float("nan"),
        "n_accents": len(errors),
    }
