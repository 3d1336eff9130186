"""Speech timing that works on any data: beat alignment against its own circular-shift null ("timing").

BC (`gesture_lit.eval.beats`) asks how close the motion's beats lie to the speech's onsets. A motion with more
beats lies closer to everything: on a real speech take (issue 37) BC rose when the motion was played 0.5 s
late and most when 5 cm of noise was added (every jitter is a beat), and on the embedded corpus it ranks a
near-still model above real motion. So BC measures beat *density* as much as timing. The timing score asks instead whether
the beats lie closer to the speech *at the true offset* than at other offsets of the same motion against the
same speech: motion denser in beats scores higher at every offset, so it gains nothing unless its beats fall
on the speech. It needs the speech and the motion only, never the real motion of the same take, so it
scores any system's output.

**Motion events** (`wrist_beats`): local minima of the wrists' speed (the mean of the two wrists' speeds,
`LeftHand` and `RightHand` by role), with a prominence of at least `prominence` (0.1) of the utterance's peak
wrist speed; a minimum at frame step t is at (t + 0.5) / fps. This is the kinematic beat of the field's BC
(Li et al. 2021, AIST++: minima of the kinetic velocity; Liu et al. 2022, BEAT, and EMAGE: minima of the
upper-body joints' velocity), restricted to the wrists: a beat gesture is a short flick of the hand whose
stroke ends, and changes direction, where the hand stops (McNeill 1992: beats are simple flicks of the hand
up and down or back and forth), and the stroke's apex is what the gesture literature times against the
pitch accent (Loehr 2004; Leonard & Cummins 2011, who find the point of maximum extension the most stably
timed point of a beat). Minima rather than acceleration peaks: a speed minimum is one point per stroke
reversal, where the deceleration peak before it and the acceleration peak after it are two, and a second
difference of positions carries three times the variance of white capture noise that a first does (6 sigma^2
against 2 sigma^2 per coordinate). The spine and head are left out: their sway and the head's nods would add
beats no hand made.

**Speech events** (`speech_events`): the f0 accents where the speech is voiced (`f0_accents`: frames whose
f0 feature is the highest within 0.25 s either side, about a syllable's neighbours, and at least
`f0_prominence`, 0.1 in log f0 or about 10 %, above the mean voiced f0 within 0.5 s either side, so the
phrase's declination does not count); the intensity onsets BC uses (`gesture_lit.eval.beats.speech_onsets`)
only for an utterance without an f0 accent (no pitch found, a monotone). Pitch accents are what beats are
timed to: a beat's apex falls near the accented syllable's f0 peak (Loehr 2004; Leonard & Cummins 2011;
Pouw et al. 2020 find f0 and amplitude peaks near the hand's peak deceleration, just before it stops), and on the embedded corpus an
accent is an f0 rise peaking at the vowel centre where its beat stroke peaks. Intensity onsets mark every
syllable's *start*, three to six a second, about 0.1 s before the vowel the stroke is timed to, so they
put the hand mid-stroke: on the embedded corpus's test split (46 utterances of 4-12 s) real motion scores
-2.6 against onsets and +10.1 against f0 accents at the same sigma, and 0.9 against the union of the two,
which the onsets dominate (three to one).

**Alignment** (`alignment_on_circle`): for each speech event the distance d (s) to the nearest motion beat,
scored exp(-d^2 / (2 sigma^2)), averaged over the utterance's speech events: BC's score, with `sigma_s`
0.1 s instead of BC's 0.3 s, because a 0.3 s kernel still gives 0.25 to a beat 0.5 s away, and beats
0.5 to 1 s apart then score alike at every offset. Distances are taken on the circle of the utterance's
duration, at the true offset as at the shifted ones, so no offset loses events off the end.

**The null** (`shift_null`): the same alignment with the motion's beats shifted circularly within the
utterance by every whole number of frames from `min_shift_s` (1 s) to the duration minus `min_shift_s`: the
exact distribution of uniform random circular shifts, with no random numbers. Within the utterance rather
than across utterances, because a circular shift keeps everything but the timing: the same motion (its
beat count and rhythm), the same speech (its event count and rhythm), the same duration; pairing motion
with other utterances' speech changes how many events there are to hit and needs equal durations, and a
test split of a few utterances gives few pairs. Shifts under `min_shift_s` are left out because a beat a few
frames off still scores (the kernel's width, and the motion's own smoothness): they are the true offset
seen slightly blurred, not chance. The shifts must cover at least half the circle (`MIN_NULL_FRACTION`), so
an utterance shorter than 4 `min_shift_s` (4 s) has no null and is left out: in one of 2-3 s the shifts
would all lie near the half-turn, moving the beats of the middle to the edges, and motion that ignores the
speech scores high, presumably because speech and gesture both avoid an utterance's edges (on the tiny
preset's 2-3 s utterances real motion of other speech scored z = 2.4 on average, above 3 in 38 % of 300
draws).
The tiny preset's utterances are all that short: its timing is NaN. The embedded corpus's are 4-12 s.

**The score** (`timing_score`): each utterance i gives its alignment a_i at the true offset, and the mean
m_i and variance v_i of its null. With an independent random shift per utterance the null of the sum of
alignments has mean sum(m_i) and variance sum(v_i), so

    timing = sum_i (a_i - m_i) / sqrt(sum_i v_i)

is the set's z-score against its own shift null: about 0 for motion that ignores the speech (whatever its
density: a still pose, noise, another utterance's motion), positive when beats fall on the speech, negative
when they avoid it; 1.64 is the 95th percentile of the null (normal approximation). Like any z it grows with
the amount of speech scored (about the square root of the number of utterances and events): compare rows
scored on the same split, as Table 1 does, not across corpora. `timing_gain` is its effect size, the mean
of a_i - m_i (BC's units at this sigma): how much closer to the speech the beats are than the same beats at
random offsets. Where the null has no spread (no beats: a still pose) an utterance adds nothing, and a set
without any spread scores 0. Pure numpy + scipy.signal.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.eval.beats import speech_onsets, speed_minima

SIGMA_S = 0.1  # s: the alignment kernel's width (module docstring: why not BC's 0.3 s)
PROMINENCE = 0.1  # of the utterance's peak wrist speed: a smaller dip is not a beat
MIN_SHIFT_S = 1.0  # s: the null's shifts are at least this far (circularly) from the true offset
MIN_NULL_FRACTION = 0.5  # of the circle: a shorter utterance (under 4 min_shift_s) has no null
F0_PROMINENCE = 0.1  # log f0 (the f0 feature's units, about 10 %): how far an accent rises above its context
ACCENT_WINDOW_S = 0.25  # s either side: an f0 accent is the highest voiced f0 this near
ACCENT_CONTEXT_S = 0.5  # s either side: the voiced f0 an accent must rise above
WRISTS = ("LeftHand", "RightHand")


def wrist_speed(poses: np.ndarray, fps: float, joint_names: Sequence[str] = UPPER_BODY_JOINTS) -> np.ndarray:
    """(T, 3 J) positions -> (T - 1,) the mean of the two wrists' speeds between consecutive frames (file
    units per second); ValueError naming the joints where a wrist is missing."""
    names = list(joint_names)
    missing = [w for w in WRISTS if w not in names]
    if missing:
        raise ValueError(f"no wrist joint {missing} among {names}: the timing score needs both wrists")
    columns = [names.index(w) for w in WRISTS]
    joints = np.asarray(poses, dtype=np.float64).reshape(len(poses), -1, 3)[:, columns]
    return np.linalg.norm(np.diff(joints, axis=0), axis=-1).mean(axis=1) * float(fps)


def wrist_beats(
    poses: np.ndarray,
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    prominence: float = PROMINENCE,
) -> np.ndarray:
    """Times (s) of the wrists' speed minima (module docstring); none for a still pose."""
    return speed_minima(wrist_speed(poses, fps, joint_names), fps, prominence)


def f0_accents(
    f0: np.ndarray,
    fps: float = 20.0,
    prominence: float = F0_PROMINENCE,
    window_s: float = ACCENT_WINDOW_S,
    context_s: float = ACCENT_CONTEXT_S,
) -> np.ndarray:
    """Times (s) of the f0 accents of an (T,) f0 contour (the speech features' column 3, log f0 units, 0
    where unvoiced): voiced frames whose f0 is the highest within `window_s` either side (a syllable's
    neighbours) and exceeds the mean voiced f0 within `context_s` either side (the phrase's declining line)
    by `prominence`. A frame's value describes its middle: an accent at frame k is at (k + 0.5) / fps."""
    f0 = np.asarray(f0, dtype=np.float64).ravel()
    voiced = f0 > 0
    if not voiced.any():
        return np.zeros(0)
    near, wide = max(1, int(round(window_s * fps))), max(1, int(round(context_s * fps)))
    padded = np.pad(f0, near, constant_values=0.0)
    highest = sliding_window_view(padded, 2 * near + 1).max(axis=1)
    sums = np.concatenate([[0.0], np.cumsum(np.where(voiced, f0, 0.0))])
    counts = np.concatenate([[0], np.cumsum(voiced)])
    frames = np.arange(len(f0))
    lo, hi = np.clip(frames - wide, 0, len(f0)), np.clip(frames + wide + 1, 0, len(f0))
    context = (sums[hi] - sums[lo]) / np.maximum(counts[hi] - counts[lo], 1)
    accents = np.flatnonzero(voiced & (f0 >= highest) & (f0 >= context + prominence))
    return merge_events((accents + 0.5) / fps, window_s)


def merge_events(times: np.ndarray, min_gap_s: float) -> np.ndarray:
    """Sorted `times` (s) with every event closer than `min_gap_s` to the last kept one dropped."""
    kept: list[float] = []
    for t in np.sort(np.asarray(times, dtype=np.float64).ravel()):
        if not kept or t - kept[-1] >= min_gap_s:
            kept.append(float(t))
    return np.array(kept)


def speech_events(
    energy: np.ndarray,
    f0: np.ndarray | None = None,
    fps: float = 20.0,
    onset_height: float = 0.3,
    onset_gap_s: float = 0.1,
    f0_prominence: float = F0_PROMINENCE,
) -> np.ndarray:
    """Times (s) of an utterance's speech events: the f0 accents of its (T,) f0 contour, or, where it has
    none (no f0 given, no voiced frame, a monotone), the intensity onsets of its (T,) energy contour as BC
    detects them (`onset_height`, `onset_gap_s`); module docstring."""
    accents = np.zeros(0) if f0 is None else f0_accents(f0, fps, f0_prominence)
    return accents if len(accents) else speech_onsets(energy, fps, onset_height, onset_gap_s)


def alignment_on_circle(
    events: np.ndarray, beats: np.ndarray, duration_s: float, shifts_s: np.ndarray, sigma_s: float = SIGMA_S
) -> np.ndarray:
    """For each shift in `shifts_s` (s), the mean over `events` (s) of exp(-d^2 / (2 sigma^2)), d the distance
    on the circle of length `duration_s` from the event to the nearest of `beats` + shift. (len(shifts),)
    array; 0 without beats; NaN without events."""
    events, beats = np.asarray(events, np.float64).ravel(), np.asarray(beats, np.float64).ravel()
    shifts_s = np.asarray(shifts_s, np.float64).ravel()
    if not (np.isfinite(sigma_s) and sigma_s > 0):
        raise ValueError(f"sigma_s must be a positive number of seconds, got {sigma_s}")
    if len(events) == 0:
        return np.full(len(shifts_s), np.nan)
    if len(beats) == 0:
        return np.zeros(len(shifts_s))
    ring = np.sort(np.mod(beats, duration_s))
    ring = np.concatenate([ring[-1:] - duration_s, ring, ring[:1] + duration_s])  # the circle's wrap
    queries = np.mod(events[None, :] - shifts_s[:, None], duration_s)  # event against beats moved by shift
    right = np.searchsorted(ring, queries)
    distance = np.minimum(queries - ring[right - 1], ring[np.minimum(right, len(ring) - 1)] - queries)
    return np.exp(-(distance**2) / (2 * sigma_s**2)).mean(axis=1)


def shift_null(
    events: np.ndarray,
    beats: np.ndarray,
    n_frames: int,
    fps: float = 20.0,
    sigma_s: float = SIGMA_S,
    min_shift_s: float = MIN_SHIFT_S,
) -> tuple[float, np.ndarray]:
    """The alignment at the true offset and at every circular shift of whole frames at least `min_shift_s`
    from it (module docstring), for an utterance of `n_frames` at `fps`: (aligned, null values). The null is
    empty where those shifts would cover less than `MIN_NULL_FRACTION` of the circle (a short utterance)."""
    first = max(1, int(np.ceil(min_shift_s * fps - 1e-9)))
    shifts = np.arange(first, n_frames - first + 1) / fps
    if n_frames - 2 * first < MIN_NULL_FRACTION * n_frames:  # too short: the null would be near the half-turn
        shifts = shifts[:0]
    duration = n_frames / fps
    aligned = float(alignment_on_circle(events, beats, duration, np.zeros(1), sigma_s)[0])
    return aligned, alignment_on_circle(events, beats, duration, shifts, sigma_s)


def timing_score(
    motions: Sequence[np.ndarray],
    events: Sequence[np.ndarray],
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    sigma_s: float = SIGMA_S,
    prominence: float = PROMINENCE,
    min_shift_s: float = MIN_SHIFT_S,
) -> dict[str, float]:
    """The timing score of `motions[i]` ((T_i, 3 J) positions at `fps`) against the speech events
    `events[i]` (s): {"timing": the z-score against the shift null, "timing_gain": the mean gain of the
    alignment over its null, "timing_null": the null's mean alignment, "n_utterances": how many had speech
    events and a null}. NaN scores where none had (module docstring)."""
    if len(motions) != len(events):
        raise ValueError(f"{len(motions)} motions for {len(events)} event lists; expected one per motion")
    gains, null_means, variances = [], [], []
    for motion, times in zip(motions, events):
        if len(times) == 0:
            continue
        beats = wrist_beats(motion, fps, joint_names, prominence)
        aligned, null = shift_null(times, beats, len(motion), fps, sigma_s, min_shift_s)
        if len(null) == 0:
            continue
        gains.append(aligned - float(null.mean()))
        null_means.append(float(null.mean()))
        variances.append(float(null.var()))
    if not gains:
        nan = float("nan")
        return {"timing": nan, "timing_gain": nan, "timing_null": nan, "n_utterances": 0}
    spread = float(np.sqrt(np.sum(variances)))
    total = float(np.sum(gains))
    z = total / spread if spread > 1e-9 else 0.0
    return {
        "timing": float(z),
        "timing_gain": float(np.mean(gains)),
        "timing_null": float(np.mean(null_means)),
        "n_utterances": len(gains),
    }
