"""Beat consistency (BC, also "BeatAlign"): do the motion's beats fall on the speech's onsets?

The field's recipe (Li et al. 2021 for dance, EMAGE and others for speech), written here from its definition:

- **motion beats** (`motion_beats`): the local minima of the upper-body speed, where a stroke stops. Speed at
  frame step t = the mean over the joints of |p_j(t + 1) - p_j(t)|, divided by its maximum over the sequence
  (so 1 is the sequence's fastest movement and the threshold is unitless); a minimum counts when its
  prominence (how far the speed falls below the lower of the two neighbouring maxima) is at least
  `prominence` (0.1), so the idle sway's tiny wobbles do not count. Its time is the middle of the frame step,
  (t + 0.5) / fps.
- **speech beats** (`speech_onsets`): onsets of the intensity contour, detected here without librosa (which
  would add numba to every install): the first column of the speech features (`gesture_lit.data.features`:
  energy = max(log(intensity in dB) - 3, 0), 5 ms Praat intensity averaged to the frame rate), its
  half-wave-rectified first difference (the energy flux), and the flux's peaks that reach `relative_height`
  (0.3) of the utterance's largest flux, at least `min_gap_s` (0.1 s) apart. An onset at the step from frame
  k to k + 1 is at (k + 1) / fps. On the embedded corpus these are its syllable onsets (about 3 a second;
  the accented syllables, about 1 a second, are the loudest).
- **score** (`beat_consistency`): for each speech onset, the distance d (s) to the nearest motion beat, scored
  exp(-d^2 / (2 sigma^2)); the mean over the utterance's onsets, then over utterances. sigma in seconds
  (`sigma_s`, 0.3 s, as EMAGE; distances are in seconds, so the frame rate does not change it). 1 when a
  beat lies on every onset; an utterance without a motion beat scores 0, one without onsets is left out.

On the embedded corpus the truth also gives the speech beats that drive its beat strokes: the accented
syllables' vowel centres (`gesture_lit.data.corpus_truth.accent_times`). `beat_consistency` with those as
onsets is reported beside the audio-detected one ("bc_accents"): it is what the corpus's motion is made to
match, while the detected onsets are what any scorer of any corpus can compute from the WAV alone. Pure numpy
+ scipy.signal.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.signal import find_peaks

SIGMA_S = 0.3  # s: the width of the alignment kernel (EMAGE's)
PROMINENCE = 0.1  # of the sequence's peak speed: a smaller dip in the speed is not a motion beat
RELATIVE_HEIGHT = 0.3  # of the utterance's largest energy flux: a smaller rise is not an onset
MIN_GAP_S = 0.1  # s between two speech onsets


def upper_body_speed(poses: np.ndarray, fps: float) -> np.ndarray:
    """(T, 3 J) positions -> (T - 1,) mean joint speed between consecutive frames, file units per second."""
    poses = np.asarray(poses, dtype=np.float64)
    joints = poses.reshape(len(poses), -1, 3)
    return np.linalg.norm(np.diff(joints, axis=0), axis=-1).mean(axis=1) * float(fps)


def speed_minima(speed: np.ndarray, fps: float, prominence: float = PROMINENCE) -> np.ndarray:
    """Times (s) of the minima of a (T - 1,) speed between frames whose prominence is at least `prominence` of
    its maximum; a minimum at step t is at (t + 0.5) / fps. None where nothing moves."""
    top = float(speed.max()) if len(speed) else 0.0
    if top <= 0:
        return np.zeros(0)
    minima, _ = find_peaks(-speed / top, prominence=prominence)
    return (minima + 0.5) / fps


def motion_beats(poses: np.ndarray, fps: float = 20.0, prominence: float = PROMINENCE) -> np.ndarray:
    """Times (s) of the motion beats of (T, 3 J) positions at `fps` (see the module docstring)."""
    return speed_minima(upper_body_speed(poses, fps), fps, prominence)


def speech_onsets(
    energy: np.ndarray,
    fps: float = 20.0,
    relative_height: float = RELATIVE_HEIGHT,
    min_gap_s: float = MIN_GAP_S,
) -> np.ndarray:
    """Times (s) of the onsets of an (T,) energy contour at `fps` (the speech features' column 0; any
    monotone loudness contour works): peaks of its rectified first difference (see the module docstring)."""
    energy = np.asarray(energy, dtype=np.float64).ravel()
    flux = np.maximum(np.diff(energy), 0.0)
    top = float(flux.max()) if len(flux) else 0.0
    if top <= 0:
        return np.zeros(0)
    peaks, _ = find_peaks(flux, height=relative_height * top, distance=max(1, int(round(min_gap_s * fps))))
    return (peaks + 1) / fps


def alignment_score(onsets: np.ndarray, beats: np.ndarray, sigma_s: float = SIGMA_S) -> float:
    """Mean over `onsets` (s) of exp(-d^2 / (2 sigma^2)), d the distance (s) to the nearest of `beats`;
    NaN without onsets, 0 without beats."""
    onsets, beats = np.asarray(onsets, np.float64).ravel(), np.asarray(beats, np.float64).ravel()
    if not (np.isfinite(sigma_s) and sigma_s > 0):
        raise ValueError(f"sigma_s must be a positive number of seconds, got {sigma_s}")
    if len(onsets) == 0:
        return float("nan")
    if len(beats) == 0:
        return 0.0
    distance = np.abs(onsets[:, None] - beats[None, :]).min(axis=1)
    return float(np.exp(-(distance**2) / (2 * sigma_s**2)).mean())


def beat_consistency(
    motions: Sequence[np.ndarray],
    onsets: Sequence[np.ndarray],
    fps: float = 20.0,
    sigma_s: float = SIGMA_S,
    prominence: float = PROMINENCE,
) -> float:
    """BC of `motions[i]` ((T_i, 3 J) positions at `fps`) against the speech onsets `onsets[i]` (s): the
    mean over utterances with onsets of `alignment_score`; in [0, 1], higher is better; NaN when no utterance
    has an onset."""
    if len(motions) != len(onsets):
        raise ValueError(f"{len(motions)} motions for {len(onsets)} onset lists; expected one per motion")
    scores = [
        alignment_score(o, motion_beats(m, fps, prominence), sigma_s)
        for m, o in zip(motions, onsets)
        if len(o)
    ]
    return float(np.mean(scores)) if scores else float("nan")
