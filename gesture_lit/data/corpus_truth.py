"""The embedded corpus's truth: its gesture modes, how a phrase's mode is read from motion, and its plans.

Every file of the embedded corpus (`gesture_lit.data.synthetic`, which draws motion with these modes) has a
*plan* beside its BVH (gesture{id}.json): id, split, seed (the per-file seed), duration_s, sample_rate,
bvh_fps, mode_probs, f0_base_hz, gain_db (the recording level, dB; from version 2 on), and phrases: start_s,
end_s, f0_start_hz, f0_end_hz, mode, and syllables: onset_s, end_s, nucleus_s (vowel centre), accented,
loudness (0 to 1), f0_rise (accent f0 factor, 1 if unaccented), unvoiced_s (length of the fricative onset, 0 if
none). Times in seconds from the start of the file. The evaluation (mode coverage, speech timing) reads the
truth from there.

Mode classification rule (`classify_phrase_modes`, used for "mode coverage"). Positions in file units
(centimetres), y up. For each phrase and each side, take the median over the phrase's frames of the wrist
height relative to its own shoulder, ``Hand.y - Arm.y`` (LeftHand - LeftArm, RightHand - RightArm):

- a hand is *active* when that median exceeds ``ACTIVE_WRIST_HEIGHT`` (-40 cm; a hanging hand is about 52 cm
  below its shoulder, a low gesture about 26 cm below);
- no active hand -> "rest" (``REST``); otherwise the side is "left", "right" or "both";
- the height is "high" when the mean median height of the active hand(s) exceeds ``HIGH_WRIST_HEIGHT``
  (-10 cm; a high gesture holds the wrist about level with the shoulder), else "low";
- the mode is f"{side}_{height}", e.g. "left_high".

Median heights are unaffected by root translation or a yaw of the body, and by the short beat strokes.
"""

from __future__ import annotations

import numpy as np

from gesture_lit.data.skeleton import UPPER_BODY_JOINTS

MODES = ["left_low", "left_high", "right_low", "right_high", "both_low", "both_high"]
REST = "rest"  # the label `classify_phrase_modes` gives a phrase without an active hand

ACTIVE_WRIST_HEIGHT = -40.0  # cm, wrist above shoulder: above this the hand is in gesture space
HIGH_WRIST_HEIGHT = -10.0  # cm: above this an active hand gestures "high"


def true_mode_distribution(mode_probs: dict[str, float] | None = None) -> dict[str, float]:
    """The probability of each mode in `MODES` order (uniform by default), normalized to sum to 1."""
    if mode_probs is None:
        return {mode: 1.0 / len(MODES) for mode in MODES}
    unknown = [m for m in mode_probs if m not in MODES]
    if unknown:
        raise ValueError(f"mode_probs: unknown mode(s) {unknown}; modes are {MODES}")
    probs = np.array([float(mode_probs.get(m, 0.0)) for m in MODES])
    if not (np.all(np.isfinite(probs)) and np.all(probs >= 0) and probs.sum() > 0):
        raise ValueError(f"mode_probs must be non-negative with a positive sum, got {dict(mode_probs)}")
    return {mode: float(p) for mode, p in zip(MODES, probs / probs.sum(), strict=True)}


def hands_of(mode: str) -> tuple[bool, bool]:
    """(left active, right active) of a mode in `MODES`, e.g. "both_low" -> (True, True)."""
    side = mode.split("_")[0]
    return side in ("left", "both"), side in ("right", "both")


def phrase_intervals(plan: dict) -> list[tuple[float, float]]:
    """(start_s, end_s) of each phrase of a plan."""
    return [(p["start_s"], p["end_s"]) for p in plan["phrases"]]


def accent_times(plan: dict) -> list[float]:
    """Times (s) of the accented syllables' vowel centres, where f0 peaks and beat strokes culminate."""
    return [s["nucleus_s"] for p in plan["phrases"] for s in p["syllables"] if s["accented"]]


def wrist_heights(positions: np.ndarray, joint_names=UPPER_BODY_JOINTS) -> np.ndarray:
    """(T, J, 3) or (T, 3 J) positions -> (T, 2) wrist heights above their shoulders, Hand.y - Arm.y (left,
    right): the quantity of the mode rule (module docstring)."""
    joint_names = list(joint_names)
    missing = [n for n in ("LeftArm", "LeftHand", "RightArm", "RightHand") if n not in joint_names]
    if missing:
        raise ValueError(f"the wrist-height rule needs the joints {missing}; got {joint_names}")
    joints = np.asarray(positions, dtype=np.float64).reshape(len(positions), len(joint_names), 3)
    return np.stack(
        [
            joints[:, joint_names.index(f"{side}Hand"), 1] - joints[:, joint_names.index(f"{side}Arm"), 1]
            for side in ("Left", "Right")
        ],
        axis=1,
    )


def classify_phrase_modes(
    positions: np.ndarray,
    phrases: list[tuple[float, float]],
    fps: float = 20.0,
    joint_names=UPPER_BODY_JOINTS,
) -> list[str]:
    """The gesture mode of each phrase by the rule in the module docstring.

    positions: (T, J, 3) or (T, 3 J) world positions in cm, y up, of the joints `joint_names` (which must
        include LeftArm, LeftHand, RightArm, RightHand), at `fps` frames per second.
    phrases: (start_s, end_s) of each phrase.
    Returns one of `MODES` or `REST` per phrase.
    """
    joint_names = list(joint_names)
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim == 2 and positions.shape[1] == 3 * len(joint_names):
        positions = positions.reshape(len(positions), len(joint_names), 3)
    if positions.ndim != 3 or positions.shape[1:] != (len(joint_names), 3) or len(positions) == 0:
        raise ValueError(
            f"positions have shape {positions.shape}, expected (T, {len(joint_names)}, 3) or "
            f"(T, {3 * len(joint_names)}) for {len(joint_names)} joints with T > 0"
        )
    height = dict(zip(("Left", "Right"), wrist_heights(positions, joint_names).T))
    n_frames = len(positions)
    modes = []
    for start, end in phrases:
        if not end >= start:
            raise ValueError(f"phrase ({start}, {end}): end before start")
        first, last = int(np.ceil(start * fps)), int(np.floor(end * fps))
        first, last = min(max(first, 0), n_frames - 1), min(max(last, 0), n_frames - 1)
        if last < first:  # a phrase shorter than a frame: its nearest frame
            first = last = min(int(round(0.5 * (start + end) * fps)), n_frames - 1)
        median = {side: float(np.median(h[first : last + 1])) for side, h in height.items()}
        active = [side for side in ("Left", "Right") if median[side] > ACTIVE_WRIST_HEIGHT]
        if not active:
            modes.append(REST)
            continue
        side = "both" if len(active) == 2 else active[0].lower()
        level = "high" if np.mean([median[s] for s in active]) > HIGH_WRIST_HEIGHT else "low"
        modes.append(f"{side}_{level}")
    return modes
