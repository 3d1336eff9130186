"""The realism figures: displacement, coordinate ranges and wrist speeds in speech and pauses."""

import numpy as np
import pytest

from gesture_lit.data.realism import (
    coordinate_ranges,
    corpus_realism,
    joint_displacement,
    pause_frames,
    wrist_speeds,
)

JOINTS = ["Spine", "LeftHand", "RightHand"]
LOUD, QUIET = np.log(70.0) - 3.0, np.log(30.0) - 3.0  # energy column values of 70 dB and 30 dB


def circle_motion(n=200, fps=20.0, radius=2.0):
    t = np.arange(n) / fps
    joints = np.zeros((n, 3, 3))
    joints[:, 0, 0], joints[:, 0, 2] = radius * np.cos(2 * np.pi * t), radius * np.sin(2 * np.pi * t)
    return joints


def test_displacement_of_a_circle_is_its_radius_and_ranges_its_diameter():
    joints = circle_motion()
    displacement = joint_displacement(joints, JOINTS)
    assert displacement["Spine"] == pytest.approx(2.0, rel=1e-3) and displacement["LeftHand"] == 0.0
    ranges = coordinate_ranges([joints.reshape(len(joints), -1)], JOINTS)
    assert ranges["Spine"][0] == pytest.approx(4.0, rel=1e-3) and ranges["Spine"][1] == 0.0


def test_wrist_speed_is_split_by_the_pauses_of_the_intensity():
    n, fps = 100, 20.0
    energy = np.where(np.arange(n) < 60, LOUD, QUIET)  # speech, then a pause 40 dB down
    assert pause_frames(energy).sum() == 40
    joints = np.zeros((n, 3, 3))
    step = np.where(np.arange(n) < 60, 3.0, 1.0)  # cm per frame: 60 cm/s in speech, 20 in the pause
    joints[:, 1, 0] = joints[:, 2, 0] = np.cumsum(step)
    speech_sum, pause_sum, n_speech, n_pause = wrist_speeds(joints.reshape(n, -1), energy, fps, JOINTS)
    assert speech_sum / n_speech == pytest.approx(60.0) and pause_sum / n_pause == pytest.approx(20.0)
    figures = corpus_realism([energy[:, None]], [joints.reshape(n, -1)], fps, JOINTS)
    assert figures["wrist_speed_ratio"] == pytest.approx(3.0)
    assert figures["smallest_range"] == {"joint": "Spine", "axis": "x", "cm": 0.0}


@pytest.mark.slow
def test_the_realism_command_writes_the_figures_of_a_split(tmp_path, capsys):
    import json

    from gesture_lit.commands.realism import main

    tiny = [
        f"paths.cache_dir={tmp_path / 'cache'}",
        *(f"data.corpus.{k}={v}" for k, v in dict(n_train=3, n_dev=1, n_test=1, max_duration_s=5.0).items()),
    ]
    out = tmp_path / "figures.json"
    assert main([*tiny, f"out={out}"]) == 0
    figures = json.loads(out.read_text())
    assert figures["n_utterances"] == 3 and set(figures["displacement_cm"]) >= {"Spine1", "LeftHand"}
    assert "wrist speed in speech" in capsys.readouterr().out
    assert main([*tiny, "split=nosuch"]) == 2
    assert "realism: split must be train, dev or test" in capsys.readouterr().err
