"""How much a corpus's motion moves, and when: figures that compare a generated corpus with captured speech.

Pure numpy on the pipeline's own arrays (world positions in cm, y up, root translation ignored, resampled to
the model rate; the prosody's energy column), so a figure means the same on the embedded corpus and on a
real one:

- `joint_displacement`: each joint's mean distance (cm) from its own mean position over one take;
- `coordinate_ranges`: max - min (cm) of every joint coordinate over a set of takes (a near-constant
  coordinate is one that per-dimension min-max scaling would stretch into an easy cue for a discriminator);
- `wrist_speeds`: mean wrist speed (cm/s) in speech and in pauses, pauses being frames whose intensity is more
  than `PAUSE_DB` below the take's 95th percentile (the definition of `gesture_lit.data.segment`).

`corpus_realism` gathers them over a list of (speech, motion) pairs. Real speech mocap (a 69 s conversational
take at 30 fps): Spine1 1.7, Neck 3.6, Head 4.3, shoulder 4.3 cm mean displacement; wrists 2.0x faster in
speech than in pauses; no coordinate's range below 1.8 cm (`REAL_SPEECH_DISPLACEMENT_CM`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gesture_lit.data.segment import intensity_db

PAUSE_DB = 25.0  # a frame is a pause when its intensity is this far (dB) below the take's 95th percentile
WRISTS = ("LeftHand", "RightHand")

# Mean displacement (cm) per joint on a real conversational speech take (issue 33's measurement).
REAL_SPEECH_DISPLACEMENT_CM = {"Spine1": 1.7, "Neck": 3.6, "Head": 4.3, "LeftArm": 4.3}
REAL_SPEECH_WRIST_RATIO = 2.0  # mean wrist speed in speech / in pauses on the same take


def _joints(positions: np.ndarray, n_joints: int) -> np.ndarray:
    positions = np.asarray(positions, dtype=np.float64)
    return positions.reshape(len(positions), n_joints, 3)


def joint_displacement(positions: np.ndarray, joint_names: Sequence[str]) -> dict[str, float]:
    """(T, 3 J) or (T, J, 3) positions (cm) -> each joint's mean distance (cm) from its mean position."""
    joints = _joints(positions, len(joint_names))
    distance = np.linalg.norm(joints - joints.mean(axis=0), axis=2).mean(axis=0)
    return {name: float(d) for name, d in zip(joint_names, distance)}


def coordinate_ranges(motions: Sequence[np.ndarray], joint_names: Sequence[str]) -> dict[str, list[float]]:
    """max - min (cm) of each joint's x, y, z over all frames of `motions` ((T_i, 3 J) each)."""
    pooled = np.concatenate([_joints(m, len(joint_names)) for m in motions], axis=0)
    ranges = pooled.max(axis=0) - pooled.min(axis=0)
    return {name: [float(v) for v in r] for name, r in zip(joint_names, ranges)}


def pause_frames(energy: np.ndarray) -> np.ndarray:
    """(T,) bool: frames whose intensity is more than `PAUSE_DB` below the take's 95th percentile."""
    level = intensity_db(energy)
    return level < np.percentile(level, 95) - PAUSE_DB


def wrist_speeds(
    positions: np.ndarray, energy: np.ndarray, fps: float, joint_names: Sequence[str]
) -> tuple[float, float, int, int]:
    """Summed speed over frames (cm/s) of both wrists in speech and in pauses, with the frame counts.

    positions: (T, 3 J) cm at `fps`; energy: (T,) the prosody's energy column. A frame's speed is that of the
    step that ends on it (frames 1 .. T-1), averaged over the two wrists. Returns (speech sum, pause sum,
    speech frames, pause frames), for pooling over takes.
    """
    joints = _joints(positions, len(joint_names))
    wrists = joints[:, [list(joint_names).index(w) for w in WRISTS]]
    speed = np.linalg.norm(np.diff(wrists, axis=0), axis=2).mean(axis=1) * fps  # (T-1,)
    pause = pause_frames(np.asarray(energy)[: len(joints)])[1:]
    return float(speed[~pause].sum()), float(speed[pause].sum()), int((~pause).sum()), int(pause.sum())


def corpus_realism(
    speech: Sequence[np.ndarray], motions: Sequence[np.ndarray], fps: float, joint_names: Sequence[str]
) -> dict:
    """The figures of the module docstring over paired takes: speech[i] (T_i, >= 1) prosody (energy first),
    motions[i] (T_i, 3 J) cm. Returns mean displacement per joint (mean over takes, cm), each coordinate's
    range over all takes (cm), the smallest range with its joint and axis, and the wrist speeds (cm/s) in
    speech and in pauses with their ratio."""
    if len(speech) != len(motions) or not motions:
        raise ValueError(f"{len(speech)} speech arrays for {len(motions)} motions; expected one each, > 0")
    displacement = [joint_displacement(m, joint_names) for m in motions]
    ranges = coordinate_ranges(motions, joint_names)
    totals = np.sum([wrist_speeds(m, s[:, 0], fps, joint_names) for s, m in zip(speech, motions)], axis=0)
    in_speech, in_pauses = totals[0] / max(totals[2], 1), totals[1] / max(totals[3], 1)
    joint, axis = min(((j, a) for j in joint_names for a in range(3)), key=lambda ja: ranges[ja[0]][ja[1]])
    return {
        "displacement_cm": {j: float(np.mean([d[j] for d in displacement])) for j in joint_names},
        "range_cm": ranges,
        "smallest_range": {"joint": joint, "axis": "xyz"[axis], "cm": ranges[joint][axis]},
        "wrist_speed_speech_cm_s": float(in_speech),
        "wrist_speed_pauses_cm_s": float(in_pauses),
        "wrist_speed_ratio": float(in_speech / in_pauses) if in_pauses > 0 else float("inf"),
        "pause_fraction": float(totals[3] / (totals[2] + totals[3])),
    }


# ------------------------------------------------------------------------------------------------- command
