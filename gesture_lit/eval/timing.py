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
- **beat error, shifted**: the same beat error with the motion played ``SHIFT_S`` late and ``SHIFT_S`` early
  against the same speech (the mean of the two; held first or last frame at the ends). Motion dense in wrist
  peaks finds a peak near every accent at any offset, so the beat error alone rewards density; the difference
  shifted minus as-is is the part that is timing (the real dev motion: 0.170 against 0.069 s).
- **stroke and hold wrist speed** (cm/s): the higher hand's wrist speed on the frames inside a phrase within
  ``STROKE_S`` of an accent (the beat strokes) and on those at least ``HOLD_GAP_S`` from every accent (the
  holds between beats). A model that smooths its beats away is slow in the strokes; one whose hands drift
  between beats is fast in the holds. Compare each with the real motion's (``speech_timing_of_real_data``).

Higher phrase agreement and lower beat error are better; the true sampler and real motion assigned to the
wrong speech (Table 1's "True sampler" and "Mismatched real motion" rows) bracket what a model can reach.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gesture_lit.data.corpus_truth import ACTIVE_WRIST_HEIGHT, phrase_intervals, wrist_heights
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS

BEAT_WINDOW_S = 0.4  # seconds either side of an accent searched for its stroke; also the error if none
SHIFT_S = 0.5  # seconds the motion is moved against its speech for the shifted beat error
STROKE_S = 0.1  # seconds either side of an accent that count as its beat stroke
HOLD_GAP_S = 0.3  # seconds from every accent beyond which a frame inside a phrase counts as a hold


def inside_phrases(plan: dict, n_frames: int, fps: float) -> np.ndarray:
    """(n_frames,) bool: whether each frame's time lies inside one of the plan's phrases."""
    t = np.arange(n_frames) / fps
    inside = np.zeros(n_frames, dtype=bool)
    for start, end in phrase_intervals(plan):
        inside |= (t >= start) & (t <= end)
    return inside


def phrase_agreement(poses: np.ndarray, plan: dict, fps: float, joint_names: Sequence[str]) -> float:
    """Fraction of frames where "a hand is active" equals "inside a phrase" (see the module docstring)."""
    heights = wrist_heights(poses, joint_names)
    inside = inside_phrases(plan, len(heights), fps)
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


def stroke_and_hold_speeds(
    poses: np.ndarray, plan: dict, fps: float, joint_names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """The higher hand's wrist speed (cm/s, central differences) on the stroke frames and on the hold frames
    inside the plan's phrases (see the module docstring): two 1-D arrays, either possibly empty."""
    names = list(joint_names)
    joints = np.asarray(poses, dtype=np.float64).reshape(len(poses), len(names), 3)
    wrists = joints[:, [names.index("LeftHand"), names.index("RightHand")]]
    n = len(wrists)
    if n < 3:
        return np.zeros(0), np.zeros(0)
    speed = np.zeros((n, 2))
    speed[1:-1] = np.linalg.norm(wrists[2:] - wrists[:-2], axis=-1) * fps / 2.0
    higher = np.argmax(wrist_heights(poses, names), axis=1)
    speed = speed[np.arange(n), higher]
    t = np.arange(n) / fps
    inside = inside_phrases(plan, n, fps)
    accents = np.array(
        [float(s["nucleus_s"]) for p in plan["phrases"] for s in p["syllables"] if s["accented"]]
    )
    gap = np.min(np.abs(t[:, None] - accents[None, :]), axis=1) if len(accents) else np.full(n, np.inf)
    inside[[0, -1]] = False  # no central difference there
    return speed[inside & (gap <= STROKE_S)], speed[inside & (gap >= HOLD_GAP_S)]


def shifted_motion(poses: np.ndarray, frames: int) -> np.ndarray:
    """(T, D) motion played `frames` late (> 0; its first frame held before it) or early (< 0; its last frame
    held after it), cut to T frames."""
    poses = np.asarray(poses)
    if frames == 0 or len(poses) == 0:
        return poses
    k = min(abs(frames), len(poses))
    if frames > 0:
        return np.concatenate([np.repeat(poses[:1], k, 0), poses[: len(poses) - k]])
    return np.concatenate([poses[k:], np.repeat(poses[-1:], k, 0)])


def speech_timing(
    motions: Sequence[np.ndarray],
    plans: Sequence[dict],
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
) -> dict[str, float]:
    """Phrase agreement (mean over utterances), beat error as is and shifted (means over accents, s) and the
    stroke and hold wrist speeds (means over their frames, cm/s) of `motions[i]` answering the speech of
    `plans[i]`."""
    if len(motions) != len(plans):
        raise ValueError(f"{len(motions)} motions for {len(plans)} plans; expected one per plan")
    agreement = [phrase_agreement(m, p, fps, joint_names) for m, p in zip(motions, plans)]
    errors = [e for m, p in zip(motions, plans) for e in beat_errors(m, p, fps, joint_names)]
    shift = int(round(SHIFT_S * fps))
    shifted = [
        e
        for m, p in zip(motions, plans)
        for frames in (shift, -shift)
        for e in beat_errors(shifted_motion(m, frames), p, fps, joint_names)
    ]
    strokes, holds = zip(*(stroke_and_hold_speeds(m, p, fps, joint_names) for m, p in zip(motions, plans)))
    strokes, holds = np.concatenate(strokes), np.concatenate(holds)
    return {
        "phrase_agreement": float(np.mean(agreement)),
        "beat_error_s": float(np.mean(errors)) if errors else float("nan"),
        "n_accents": len(errors),
        "beat_error_shifted_s": float(np.mean(shifted)) if shifted else float("nan"),
        "stroke_wrist_speed": float(strokes.mean()) if len(strokes) else float("nan"),
        "hold_wrist_speed": float(holds.mean()) if len(holds) else float("nan"),
    }
