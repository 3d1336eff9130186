"""The synthetic corpus: layout, determinism, multimodal gestures, and speech that Praat can analyse."""

import json
import wave

import numpy as np
import parselmouth
import pytest
from long_takes import read_wav

from gesture_lit.data.bvh import load_bvh, resample, save_bvh
from gesture_lit.data.corpus_truth import (
    MODES,
    accent_times,
    classify_phrase_modes,
    phrase_intervals,
    true_mode_distribution,
)
from gesture_lit.data.features import extract_prosody
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.data.synthetic import F0_LIMITS_HZ, generate_corpus, sample_motion

TINY = dict(n_train=4, n_dev=2, n_test=2, min_duration_s=4.0, max_duration_s=6.0, progress=False)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    return generate_corpus(tmp_path_factory.mktemp("synthetic") / "corpus", seed=3, **TINY)


@pytest.fixture(scope="module")
def corpus_v2(tmp_path_factory):
    return generate_corpus(tmp_path_factory.mktemp("synthetic_v2") / "corpus", seed=3, version=2, **TINY)


def plans(root):
    return [json.loads(p.read_text()) for p in sorted((root / "motion").glob("gesture*.json"))]


def upper_body_at_20fps(bvh):
    positions = bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)]
    return resample(positions, bvh.fps, 20.0)


def wrist_heights(bvh):
    """Hand height above its shoulder (Arm joint) per side, (T,) each, in cm."""
    positions = bvh.positions(translation_channels=False)
    return {
        side: positions[:, bvh.index(f"{side}Hand")[0], 1] - positions[:, bvh.index(f"{side}Arm")[0], 1]
        for side in ("Left", "Right")
    }


def active_sides(mode):
    side = mode.split("_")[0]
    return [s for s in ("Left", "Right") if side in (s.lower(), "both")]


# ----------------------------------------------------------------------------------------------------------
# Layout and caching


def test_layout_ids_and_corpus_json(corpus):
    info = json.loads((corpus / "corpus.json").read_text())
    assert info["splits"] == {"train": [20, 21, 22, 23], "dev": [1093, 1095], "test": [1092, 1094]}
    ids = [i for split in info["splits"].values() for i in split]
    assert sorted(int(p.stem[5:]) for p in (corpus / "speech").glob("audio*.wav")) == sorted(ids)
    assert sorted(int(p.stem[7:]) for p in (corpus / "motion").glob("gesture*.bvh")) == sorted(ids)
    assert sorted(p.name for p in corpus.parent.iterdir()) == ["corpus"]  # no temporary folder left behind
    assert info["parameters"]["seed"] == 3 and info["parameters"]["n_train"] == 4
    assert sum(info["true_mode_distribution"].values()) == pytest.approx(1.0)

    fps_seen = set()
    for plan in plans(corpus):
        with wave.open(str(corpus / "speech" / f"audio{plan['id']}.wav")) as f:
            assert (f.getnchannels(), f.getsampwidth(), f.getframerate()) == (1, 2, 22050)
            duration = f.getnframes() / f.getframerate()
        assert 4.0 <= duration <= 6.0 and duration == pytest.approx(plan["duration_s"], abs=1e-3)
        bvh = load_bvh(corpus / "motion" / f"gesture{plan['id']}.bvh")
        assert bvh.fps == pytest.approx(plan["bvh_fps"], rel=1e-4)
        assert bvh.n_frames == round(plan["duration_s"] * plan["bvh_fps"])
        fps_seen.add(plan["bvh_fps"])
        starts, ends = np.array(phrase_intervals(plan)).T
        assert starts[0] > 0.15 and ends[-1] < plan["duration_s"] - 0.15  # starts and ends with a pause
        pauses = starts[1:] - ends[:-1]
        assert np.all((pauses >= 0.3) & (pauses <= 1.0))
        assert all(p["mode"] in MODES for p in plan["phrases"])
    assert fps_seen == {24, 100}


def test_second_call_does_nothing(corpus):
    stamps = {p: p.stat().st_mtime_ns for p in [corpus / "corpus.json", *sorted(corpus.rglob("*.bvh"))]}
    assert generate_corpus(corpus, seed=3, **TINY) == corpus
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps


def test_other_parameters_replace_the_corpus_but_not_a_foreign_folder(tmp_path):
    root = generate_corpus(
        tmp_path / "c", seed=0, n_train=1, n_dev=1, n_test=1, max_duration_s=4.0, progress=False
    )
    generate_corpus(root, seed=0, n_train=2, n_dev=1, n_test=1, max_duration_s=4.0, progress=False)
    assert json.loads((root / "corpus.json").read_text())["splits"]["train"] == [20, 21]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]

    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(FileExistsError, match="mine"):
        generate_corpus(tmp_path / "mine", n_train=1, n_dev=1, n_test=1, max_duration_s=4.0, progress=False)
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"


@pytest.mark.parametrize(
    "bad, message",
    [
        (dict(n_test=47), "n_test"),
        (dict(min_duration_s=5.0, max_duration_s=4.0), "min_duration_s"),
        (dict(mode_probs={"left_middle": 1.0}), "left_middle"),
        (dict(motion_fps=()), "motion_fps"),
        (dict(f0_base_range_hz=[200.0, 100.0]), r"f0_base_range_hz must satisfy 75 <= min <= max <= 250"),
        (dict(f0_base_range_hz=[120.0]), r"f0_base_range_hz must be two numbers"),
        (dict(gain_range_db=[0.0, 6.0]), r"gain_range_db must satisfy .* got \[0, 6\]"),
    ],
)
def test_bad_arguments_raise(tmp_path, bad, message):
    with pytest.raises(ValueError, match=message):
        generate_corpus(tmp_path / "c", **{**dict(n_train=1, n_dev=1, n_test=1, progress=False), **bad})
    assert not (tmp_path / "c").exists()


# ----------------------------------------------------------------------------------------------------------
# Determinism


def test_same_seed_gives_identical_files_other_seed_differs(corpus, tmp_path):
    # A smaller corpus with the same seed: its files (ids 20, 21, 1093, 1092) depend only on (seed, id).
    small = generate_corpus(tmp_path / "same", seed=3, **{**TINY, "n_train": 2, "n_dev": 1, "n_test": 1})
    other = generate_corpus(tmp_path / "other", seed=4, **{**TINY, "n_train": 2, "n_dev": 1, "n_test": 1})
    for file_id in (20, 21, 1092, 1093):
        for name in (
            f"speech/audio{file_id}.wav",
            f"motion/gesture{file_id}.bvh",
            f"motion/gesture{file_id}.json",
        ):
            assert (small / name).read_bytes() == (corpus / name).read_bytes(), name
            assert (other / name).read_bytes() != (corpus / name).read_bytes(), name
    wav = "speech/audio21.wav"
    np.testing.assert_array_equal(extract_prosody(small / wav), extract_prosody(corpus / wav))
    assert not np.array_equal(extract_prosody(other / wav)[:60], extract_prosody(corpus / wav)[:60])


def test_sample_motion_reproduces_the_corpus_file(corpus, tmp_path):
    plan = json.loads((corpus / "motion" / "gesture22.json").read_text())
    bvh, modes = sample_motion(plan, plan["seed"])
    assert modes == [p["mode"] for p in plan["phrases"]]
    save_bvh(tmp_path / "again.bvh", bvh)
    assert (tmp_path / "again.bvh").read_bytes() == (corpus / "motion" / "gesture22.bvh").read_bytes()


# ----------------------------------------------------------------------------------------------------------
# Skeleton


def test_bvh_rereads_with_the_upper_body_skeleton(corpus):
    bvh = load_bvh(corpus / "motion" / "gesture20.bvh")
    names = bvh.joint_names
    assert set(UPPER_BODY_JOINTS + ["Hips", "LeftShoulder", "RightShoulder"]) <= set(names)
    head_end = bvh.joints[bvh.index("Head_End")[0]]
    assert head_end.end_site and names[head_end.parent] == "Head"
    for side in ("Left", "Right"):  # clavicles between Spine1 and the arms
        shoulder = bvh.joints[bvh.index(f"{side}Shoulder")[0]]
        assert names[shoulder.parent] == "Spine1"
        assert names[bvh.joints[bvh.index(f"{side}Arm")[0]].parent] == f"{side}Shoulder"
    root = bvh.joints[0]
    assert root.name == "Hips" and root.parent == -1 and len(root.channels) == 6
    orders = {"".join(c[0] for c in j.channels if c.endswith("rotation")) for j in bvh.joints if j.channels}
    assert {"ZXY", "ZYX"} <= orders

    positions = bvh.positions()
    rest = positions[0]  # arms hang at the first frame: hands well below the shoulders, head on top
    for side in ("Left", "Right"):
        assert rest[bvh.index(f"{side}Hand")[0], 1] < rest[bvh.index(f"{side}Arm")[0], 1] - 45.0
    assert rest[bvh.index("Head_End")[0], 1] == positions[0, :, 1].max()
    assert 150.0 < rest[bvh.index("Head_End")[0], 1] < 190.0  # centimetre-like units
    assert np.abs(np.diff(positions, axis=0)).max() * bvh.fps < 400.0  # smooth: no joint faster than 4 m/s


# ----------------------------------------------------------------------------------------------------------
# Gestures


@pytest.mark.parametrize("version", [2, 3])
def test_classifier_recovers_the_drawn_modes(corpus, corpus_v2, version):
    corpus = {2: corpus_v2, 3: corpus}[version]
    correct = total = 0
    rest_windows = []
    for plan in plans(corpus):
        positions = upper_body_at_20fps(load_bvh(corpus / "motion" / f"gesture{plan['id']}.bvh"))
        phrases = phrase_intervals(plan)
        found = classify_phrase_modes(positions, phrases)
        assert classify_phrase_modes(positions.reshape(len(positions), -1), phrases) == found
        drawn = [p["mode"] for p in plan["phrases"]]
        correct += sum(a == b for a, b in zip(found, drawn, strict=True))
        total += len(drawn)
        pause_centres = [0.5 * (a[1] + b[0]) for a, b in zip(phrases[:-1], phrases[1:], strict=True)]
        rest_windows += classify_phrase_modes(positions, [(t - 0.05, t + 0.05) for t in pause_centres])
    assert total >= 10 and correct == total
    if version == 2:  # version 2 rests in the middle of every pause; version 3 may hold or still retract
        assert rest_windows and set(rest_windows) == {"rest"}


def test_classifier_rejects_bad_input():
    with pytest.raises(ValueError, match="shape"):
        classify_phrase_modes(np.zeros((10, 5, 3)), [(0.0, 0.4)])
    with pytest.raises(ValueError, match="LeftHand"):
        classify_phrase_modes(np.zeros((10, 2, 3)), [(0.0, 0.4)], joint_names=["LeftArm", "RightArm"])


def test_gestures_are_multimodal_and_version_2_beats_every_accent(corpus_v2):
    corpus = corpus_v2
    drawn = [p["mode"] for plan in plans(corpus) for p in plan["phrases"]]
    assert len(set(drawn)) >= 3
    assert any("left" in m or "both" in m for m in drawn) and any("right" in m or "both" in m for m in drawn)

    plan = max(plans(corpus), key=lambda p: len(p["phrases"]))
    samples = [sample_motion(plan, seed, fps=100.0) for seed in (11, 12, 13)]
    assert len({tuple(modes) for _, modes in samples}) > 1  # the same speech, different gestures
    accents = accent_times(plan)
    assert accents
    for bvh, modes in samples:
        assert classify_phrase_modes(upper_body_at_20fps(bvh), phrase_intervals(plan)) == modes
        heights = wrist_heights(bvh)
        t = np.arange(bvh.n_frames) / bvh.fps
        for phrase, mode in zip(plan["phrases"], modes, strict=True):
            for syllable in phrase["syllables"]:
                if not syllable["accented"]:
                    continue
                window = np.abs(t - syllable["nucleus_s"]) <= 0.15
                for side in active_sides(mode):  # each beat peaks at its accent, in every sample
                    peak = t[window][np.argmax(heights[side][window])]
                    assert abs(peak - syllable["nucleus_s"]) < 0.03


def test_mode_probabilities():
    assert true_mode_distribution() == {m: pytest.approx(1 / 6) for m in MODES}
    probs = true_mode_distribution({"left_high": 3.0, "both_low": 1.0})
    assert probs["left_high"] == pytest.approx(0.75) and probs["both_low"] == pytest.approx(0.25)
    assert sum(probs.values()) == pytest.approx(1.0) and list(probs) == MODES
    with pytest.raises(ValueError, match="non-negative"):
        true_mode_distribution({"left_high": -1.0})


def test_mode_probs_steer_the_drawn_modes(corpus):
    plan = dict(
        json.loads((corpus / "motion" / "gesture20.json").read_text()), mode_probs={"right_high": 1.0}
    )
    for seed in range(3):
        _, modes = sample_motion(plan, seed)
        assert set(modes) == {"right_high"}


# ----------------------------------------------------------------------------------------------------------
# Speech


def test_praat_finds_voicing_and_accents(corpus):
    f0 = {True: [], False: []}
    level = {True: [], False: []}
    pause_f0 = []
    for plan in plans(corpus):
        sound = parselmouth.Sound(str(corpus / "speech" / f"audio{plan['id']}.wav"))
        pitch, intensity = sound.to_pitch(time_step=0.005), sound.to_intensity()
        for phrase in plan["phrases"]:
            for s in phrase["syllables"]:
                f0[s["accented"]].append(pitch.get_value_at_time(s["nucleus_s"]))
                level[s["accented"]].append(intensity.get_value(s["nucleus_s"]))
        phrases = phrase_intervals(plan)
        pause_f0 += [
            pitch.get_value_at_time(0.5 * (a[1] + b[0]))
            for a, b in zip(phrases[:-1], phrases[1:], strict=True)
        ]
    accented, unaccented = np.array(f0[True]), np.array(f0[False])
    assert np.isfinite(accented).all() and np.isfinite(unaccented).mean() > 0.9  # voiced vowels
    assert np.isnan(pause_f0).all()  # silent pauses
    low, high = F0_LIMITS_HZ
    assert low < np.nanmin(unaccented) and np.nanmax(accented) < 1.02 * high
    assert np.mean(accented) > 1.15 * np.nanmean(unaccented)  # pitch accents
    assert np.mean(level[True]) > np.mean(level[False]) + 3.0  # accents are louder (dB)


def test_prosody_features_see_the_accents(corpus):
    plan = json.loads((corpus / "motion" / "gesture21.json").read_text())
    prosody = extract_prosody(corpus / "speech" / "audio21.wav", fps=20.0)
    frame = lambda t: min(int(t * 20.0), len(prosody) - 1)  # noqa: E731
    syllables = [s for p in plan["phrases"] for s in p["syllables"]]
    at = {a: prosody[[frame(s["nucleus_s"]) for s in syllables if s["accented"] == a]] for a in (True, False)}
    assert (prosody[:, 3] > 0).mean() > 0.3  # voiced frames carry f0
    assert at[True][:, 3].mean() > at[False][:, 3].mean()  # higher log f0 at accents
    assert at[True][:, 0].mean() > at[False][:, 0].mean()  # and more energy


def test_the_voice_range_and_the_recording_level_change_the_speech_and_not_the_plan(tmp_path):
    """A file's phrases, accents and motion depend only on (seed, id); its speaker's f0 base and its level
    are drawn from the voice settings, and the WAV scales with the level."""
    common = dict(n_train=1, n_dev=0, n_test=0, max_duration_s=4.0, progress=False)
    low = generate_corpus(
        tmp_path / "low", f0_base_range_hz=[90.0, 90.0], gain_range_db=[-6.0, -6.0], **common
    )
    high = generate_corpus(tmp_path / "high", f0_base_range_hz=[200.0, 200.0], gain_range_db=[0, 0], **common)
    plan_low, plan_high = (json.loads((c / "motion" / "gesture20.json").read_text()) for c in (low, high))
    assert (plan_low["f0_base_hz"], plan_high["f0_base_hz"]) == (90.0, 200.0)
    assert (plan_low["gain_db"], plan_high["gain_db"]) == (-6.0, 0.0)
    strip = ("f0_base_hz", "gain_db", "f0_start_hz", "f0_end_hz")
    for plan in (plan_low, plan_high):
        plan.update(phrases=[{k: v for k, v in p.items() if k not in strip} for p in plan["phrases"]])
        for key in strip[:2]:
            plan.pop(key)
    assert plan_low == plan_high
    assert (low / "motion" / "gesture20.bvh").read_bytes() == (high / "motion" / "gesture20.bvh").read_bytes()
    peak = [np.abs(read_wav(corpus / "speech" / "audio20.wav")[0]).max() for corpus in (low, high)]
    assert 0.4 < peak[0] / peak[1] < 0.6  # -6 dB: a factor 0.5 (the two voices' waveforms differ a little)


# ----------------------------------------------------------------------------------------------------------
# Version 3: a body that moves as captured speech does; version 2 kept


def test_version_2_is_kept_beside_version_3(corpus, corpus_v2):
    for v3, v2 in zip(plans(corpus), plans(corpus_v2), strict=True):
        assert v3["generator_version"] == 3 and "generator_version" not in v2 and "motion_draws" not in v2
        assert v3["phrases"][0]["syllables"] == v2["phrases"][0]["syllables"]  # the same speech plan
    spine = {v: load_bvh(c / "motion" / "gesture20.bvh").joints[1] for v, c in ((2, corpus_v2), (3, corpus))}
    assert spine[2].name == spine[3].name == "Spine"
    np.testing.assert_array_equal(spine[2].offset, [0.0, 8.0, 0.0])
    assert spine[3].offset[2] < 0  # version 3's lumbar joint sits behind the hips' centre
    assert json.loads((corpus_v2 / "corpus.json").read_text())["parameters"]["generator_version"] == 2
    with pytest.raises(ValueError, match="version"):
        generate_corpus(corpus_v2.parent / "bad", version=4, **TINY)


def test_version_3_true_sampler_is_the_files_own_sampler(corpus, tmp_path):
    all_plans = plans(corpus)
    for plan in all_plans[:3]:
        bvh, modes = sample_motion(plan, plan["seed"])
        save_bvh(tmp_path / "again.bvh", bvh)
        assert (tmp_path / "again.bvh").read_bytes() == (
            corpus / "motion" / f"gesture{plan['id']}.bvh"
        ).read_bytes()
    # Every draw is in the plan: one beat entry per accent of a gesturing phrase, the units of each hand.
    draws = [plan["motion_draws"] for plan in all_plans]
    n_accents = sum(
        len([s for s in p["syllables"] if s["accented"]]) for plan in all_plans for p in plan["phrases"]
    )
    assert sum(len(d["beats"]) for d in draws) == n_accents
    beats = [b["beat"] for d in draws for b in d["beats"]]
    assert any(beats) and not all(beats)  # an accent may get no beat
    units = [u for d in draws for side in ("left", "right") for u in d["units"][side]]
    assert any(u["holds"] for u in units)  # a hand held through a pause
    assert any(u["prep_start_s"] < all_plans[0]["duration_s"] for u in units)
    # Fresh seeds: other modes and draws, and the mode rule reads every sampled phrase's mode.
    plan = max(all_plans, key=lambda p: len(p["phrases"]))
    found_modes = set()
    for seed in range(6):
        bvh, modes = sample_motion(plan, seed, fps=20.0)
        assert classify_phrase_modes(upper_body_at_20fps(bvh), phrase_intervals(plan)) == modes
        found_modes.add(tuple(modes))
    assert len(found_modes) > 1


@pytest.mark.slow
def test_version_3_moves_like_captured_speech(tmp_path):
    """Issue 33's realism figures on a 30-utterance version-3 corpus, through the real pipeline."""
    from gesture_lit.data.corpus import TakeuchiCorpus
    from gesture_lit.data.prepare import FeatureSettings, extract_utterance
    from gesture_lit.data.realism import REAL_SPEECH_DISPLACEMENT_CM, corpus_realism

    root = generate_corpus(tmp_path / "v3", n_train=30, n_dev=1, n_test=1, seed=1, progress=False)
    settings = FeatureSettings(joints=tuple(UPPER_BODY_JOINTS))
    arrays = [extract_utterance(u, settings) for u in TakeuchiCorpus(root).splits().train]
    figures = corpus_realism(
        [a["speech"] for a in arrays], [a["motion"] for a in arrays], 20.0, UPPER_BODY_JOINTS
    )
    for joint, real in REAL_SPEECH_DISPLACEMENT_CM.items():
        assert 0.5 * real <= figures["displacement_cm"][joint] <= 2.0 * real, (
            joint,
            figures["displacement_cm"],
        )
    assert figures["smallest_range"]["cm"] >= 0.5, figures["smallest_range"]
    assert 1.2 <= figures["wrist_speed_ratio"] <= 3.0, figures
