"""Speech timing on the embedded corpus: the true motion of an utterance against motion for other speech."""

import numpy as np
import pytest

from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.data.synthetic import sample_motion
from gesture_lit.eval.timing import BEAT_WINDOW_S, speech_timing


def plan(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    phrases, t = [], 0.4
    while t < 9.0:
        length = rng.uniform(1.2, 2.5)
        syllables = [
            {
                "nucleus_s": float(s),
                "loudness": float(rng.uniform(0.5, 1.0)),
                "accented": bool(rng.random() < 0.35),
            }
            for s in np.arange(t + 0.1, t + length, 0.22)
        ]
        phrases.append({"start_s": float(t), "end_s": float(t + length), "syllables": syllables})
        t += length + rng.uniform(0.4, 0.8)
    return {"id": seed, "duration_s": t + 0.3, "bvh_fps": 20.0, "phrases": phrases}


def motion(p: dict, seed: int) -> np.ndarray:
    bvh, _ = sample_motion(p, seed)
    positions = bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)]
    return positions.reshape(len(positions), -1)


def test_true_motion_times_its_speech_and_other_speech_does_not():
    plans = [plan(s) for s in range(6)]
    true = speech_timing([motion(p, 100 + i) for i, p in enumerate(plans)], plans)
    # each utterance answered by the motion of another one's speech (cut or held to its length)
    others = []
    for i, p in enumerate(plans):
        other = motion(plans[(i + 1) % len(plans)], 200 + i)
        n = int(round(p["duration_s"] * 20))
        others.append(np.concatenate([other, np.repeat(other[-1:], max(0, n - len(other)), 0)])[:n])
    wrong = speech_timing(others, plans)
    assert true["phrase_agreement"] > 0.8
    assert true["beat_error_s"] < 0.05
    assert wrong["phrase_agreement"] < true["phrase_agreement"] - 0.1
    assert wrong["beat_error_s"] > 3 * true["beat_error_s"]
    assert 0 <= wrong["beat_error_s"] <= BEAT_WINDOW_S
    # played 0.5 s off, the true motion loses its timing; the motion of other speech has none to lose
    assert true["beat_error_shifted_s"] > 3 * true["beat_error_s"]
    assert abs(wrong["beat_error_shifted_s"] - wrong["beat_error_s"]) < 0.05
    # the strokes are fast and the holds slow in the true motion; a smoothed copy is slow in its strokes
    assert true["stroke_wrist_speed"] > 2 * true["hold_wrist_speed"]
    kernel = np.ones(9) / 9
    smoothed = [
        np.stack(
            [np.convolve(np.pad(m[:, d], 4, mode="edge"), kernel, "valid") for d in range(m.shape[1])], 1
        )
        for m in (motion(p, 100 + i) for i, p in enumerate(plans))
    ]
    slow = speech_timing(smoothed, plans)
    assert slow["stroke_wrist_speed"] < 0.8 * true["stroke_wrist_speed"]


def test_still_motion_has_no_beats():
    p = plan(1)
    still = np.repeat(motion(p, 1)[:1], int(p["duration_s"] * 20), axis=0)
    result = speech_timing([still], [p])
    assert result["beat_error_s"] == pytest.approx(BEAT_WINDOW_S)
    assert result["stroke_wrist_speed"] == 0.0 and result["hold_wrist_speed"] == 0.0


def test_one_plan_per_motion():
    with pytest.raises(ValueError, match="one per plan"):
        speech_timing([np.zeros((10, 33))], [])
