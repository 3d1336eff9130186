"""The timing score against its own circular-shift null (gesture_lit.eval.synchrony): its parts, the embedded
corpus, real motion capture takes through the scorer, and Table 1's column."""

import json

import numpy as np
import pytest
from timed_speech import played_late, stroke_accents, voice, write_wav

from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.eval.beats import beat_consistency, speech_onsets
from gesture_lit.eval.synchrony import (
    alignment_on_circle,
    f0_accents,
    shift_null,
    speech_events,
    timing_score,
    wrist_beats,
)

FPS = 20.0
HAND = UPPER_BODY_JOINTS.index("RightHand")


def stroke_motion(stroke_ends, n_frames: int, rng=None) -> np.ndarray:
    """(T, 33): a still body whose right hand swings between consecutive `stroke_ends` (a half cosine), so
    its speed is zero at each of them; with `rng`, a little smooth sway of every joint."""
    motion = np.tile(np.arange(33, dtype=np.float64), (n_frames, 1))
    t = np.arange(n_frames) / FPS
    ends = np.concatenate([[0.0], np.sort(stroke_ends), [n_frames / FPS]])
    segment = np.clip(np.searchsorted(ends, t, side="right") - 1, 0, len(ends) - 2)
    phase = np.clip((t - ends[segment]) / (ends[segment + 1] - ends[segment]), 0.0, 1.0)
    eased = (1 - np.cos(np.pi * phase)) / 2
    motion[:, 3 * HAND + 1] += np.where(segment % 2 == 0, eased, 1 - eased) * 20.0
    if rng is not None:
        motion += 0.3 * np.sin(2 * np.pi * rng.uniform(0.1, 0.4, 33) * t[:, None] + rng.uniform(0, 6, 33))
    return motion


# ----------------------------------------------------------------------------------------------------------
# The parts


def test_alignment_is_measured_on_the_circle_and_the_null_leaves_out_near_shifts():
    # An event at 0.05 s and a beat at 9.95 s of a 10 s utterance are 0.1 s apart across the wrap.
    assert alignment_on_circle([0.05], [9.95], 10.0, [0.0], 0.1)[0] == pytest.approx(np.exp(-0.5))
    assert alignment_on_circle([1.0], [0.5], 10.0, [0.5, 1.5], 0.1) == pytest.approx([1.0, np.exp(-50)])
    assert np.isnan(alignment_on_circle([], [1.0], 10.0, [0.0])[0])
    assert alignment_on_circle([1.0], [], 10.0, [0.0])[0] == 0.0
    aligned, null = shift_null([2.0], [2.0], 200, FPS, 0.1, min_shift_s=1.0)
    assert aligned == pytest.approx(1.0)
    assert len(null) == 200 - 2 * 20 + 1 and null.max() < np.exp(-0.5 * (1.0 / 0.1) ** 2) + 1e-12
    assert len(shift_null([1.0], [1.0], 80, FPS, 0.1, 1.0)[1]) == 41  # 4 s: shifts of 1 to 3 s
    assert len(shift_null([1.0], [1.0], 79, FPS, 0.1, 1.0)[1]) == 0  # too short: less than half the circle


def test_wrist_beats_are_the_stroke_ends_and_a_still_pose_has_none():
    ends = [0.8, 1.9, 3.1, 4.0, 5.2]
    beats = wrist_beats(stroke_motion(ends, 130), FPS)
    assert len(beats) == len(ends) and np.max(np.abs(beats - ends)) <= 0.5 / FPS + 1e-9
    assert len(wrist_beats(np.repeat(stroke_motion(ends, 130)[:1], 130, axis=0), FPS)) == 0
    with pytest.raises(ValueError, match="wrist"):
        wrist_beats(np.zeros((10, 30)), FPS, UPPER_BODY_JOINTS[:10])
    from gesture_lit.eval.standard import GestureMetrics

    other = GestureMetrics()  # joints of other roles: no timing score, and no error
    other.joint_names = [f"joint{i}" for i in range(11)]
    assert np.isnan(other.timing([np.zeros((100, 33))], [np.array([1.0])])["timing"])


def test_f0_accents_are_the_rises_above_the_declining_line_and_onsets_stand_in_without_pitch():
    t = np.arange(120) / FPS
    f0 = 1.0 - 0.05 * t  # a phrase's declination, voiced throughout but for short gaps between syllables
    f0[(np.arange(120) % 5) == 4] = 0.0
    accents = [1.2, 3.4, 4.9]
    for a in accents:
        f0 += np.where(f0 > 0, 0.3 * np.exp(-0.5 * ((t + 0.5 / FPS - a) / 0.05) ** 2), 0.0)
    found = f0_accents(f0, FPS)
    assert len(found) == 3 and np.max(np.abs(found - accents)) <= 1.0 / FPS
    assert len(f0_accents(np.where(f0 > 0, 1.0 - 0.05 * t, 0.0), FPS)) == 0  # the declination alone
    energy = np.zeros(120)
    energy[[20, 60]] = 1.0
    assert speech_events(energy, np.zeros(120), FPS) == pytest.approx(speech_onsets(energy, FPS))


def test_density_alone_raises_bc_but_not_the_timing_score():
    """Beats on the speech events score high; many beats at random score nearly as high a BC, and timing at chance;
    a still pose scores 0; the same beats played 0.5 s late lose the timing score."""
    rng = np.random.default_rng(0)
    n_frames, motions, dense, events = 240, [], [], []
    for _ in range(12):
        ends = np.cumsum(rng.uniform(0.7, 1.3, 12))
        ends = ends[ends < n_frames / FPS - 0.5]
        events.append(ends + rng.normal(0, 0.03, len(ends)))
        motions.append(stroke_motion(ends, n_frames, rng))
        dense.append(stroke_motion(np.sort(rng.uniform(0.2, n_frames / FPS - 0.2, 50)), n_frames, rng))
    aligned = timing_score(motions, events, FPS)
    late = timing_score([played_late(m, 0.5, FPS) for m in motions], events, FPS)
    random_dense = timing_score(dense, events, FPS)
    still = timing_score([np.repeat(m[:1], n_frames, axis=0) for m in motions], events, FPS)
    assert aligned["timing"] > 8 and aligned["timing_gain"] > 0.5, aligned
    assert late["timing"] < 2, late
    assert abs(random_dense["timing"]) < 3, random_dense
    # BC gives the random beats nearly the aligned ones' score, and more than the late ones'
    late_bc = beat_consistency([played_late(m, 0.5, FPS) for m in motions], events, FPS)
    assert beat_consistency(dense, events, FPS) > max(0.8, late_bc)
    assert still == {"timing": 0.0, "timing_gain": 0.0, "timing_null": 0.0, "n_utterances": 12}
    nothing = timing_score(motions, [np.zeros(0)] * 12, FPS)
    assert np.isnan(nothing["timing"]) and nothing["n_utterances"] == 0


# ----------------------------------------------------------------------------------------------------------
# The embedded corpus: real motion above itself played late, noise not above it, still at chance, the true
# sampler above mismatched real motion


@pytest.fixture(scope="module")
def corpus_speech(tmp_path_factory):
    """16 test utterances of 8-12 s of the embedded corpus (the tiny preset's 2 of 2-3 s hold a handful of
    accents: too few for any ordering), with 8 training ones: features and plans."""
    from gesture_lit.data.corpus import TakeuchiCorpus
    from gesture_lit.data.prepare import FeatureSettings, extract_utterance
    from gesture_lit.data.synthetic import generate_corpus

    root = generate_corpus(
        tmp_path_factory.mktemp("timing") / "synthetic", n_train=8, n_dev=1, n_test=16, min_duration_s=8.0,
        max_duration_s=12.0, progress=False,
    )  # fmt: skip
    settings = FeatureSettings(fps=FPS, joints=tuple(UPPER_BODY_JOINTS))
    splits = TakeuchiCorpus(root).splits()
    test = [extract_utterance(u, settings) for u in splits.test]
    train = [extract_utterance(u, settings)["motion"].astype(np.float64) for u in splits.train]
    plans = [json.loads(u.bvh.with_suffix(".json").read_text()) for u in splits.test]
    return test, train, plans


def test_on_the_embedded_corpus_the_timing_score_orders_what_bc_does_not(corpus_speech):
    from gesture_lit.data.synthetic import sample_motion

    test, train, plans = corpus_speech
    real = [item["motion"].astype(np.float64) for item in test]
    events = [speech_events(item["speech"][:, 0], item["speech"][:, 3], FPS) for item in test]
    rng = np.random.default_rng(1)
    true = []
    for plan, motion in zip(plans, real):
        bvh, _ = sample_motion(plan, seed=500 + int(plan["id"]), fps=FPS)
        positions = bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)]
        positions = positions.reshape(len(positions), -1)[: len(motion)]
        true.append(np.concatenate([positions, np.repeat(positions[-1:], len(motion) - len(positions), 0)]))
    mismatched = []
    for motion in real:
        source = train[rng.integers(len(train))]
        source = np.concatenate([source] * (len(motion) // len(source) + 1))
        start = rng.integers(len(source) - len(motion) + 1)
        mismatched.append(source[start : start + len(motion)])
    score = {
        "real": timing_score(real, events, FPS)["timing"],
        "late 0.5 s": timing_score([played_late(m, 0.5, FPS) for m in real], events, FPS)["timing"],
        "late 1 s": timing_score([played_late(m, 1.0, FPS) for m in real], events, FPS)["timing"],
        "noise 5 cm": timing_score([m + rng.normal(0, 5.0, m.shape) for m in real], events, FPS)["timing"],
        "still": timing_score([np.repeat(m[:1], len(m), axis=0) for m in real], events, FPS)["timing"],
        "true sampler": timing_score(true, events, FPS)["timing"],
        "mismatched": timing_score(mismatched, events, FPS)["timing"],
    }
    assert score["real"] > 3.0, score
    assert score["real"] > score["late 0.5 s"] + 2.0 and score["real"] > score["late 1 s"] + 2.0, score
    assert score["noise 5 cm"] < score["real"] - 2.0, score
    assert score["still"] == 0.0
    assert score["true sampler"] > score["mismatched"] + 2.0, score
    assert abs(score["mismatched"]) < 3.0, score
    # BC, for contrast: noise scores above the real motion (every jitter is a beat)
    onsets = [speech_onsets(item["speech"][:, 0], FPS) for item in test]
    noisy = [m + rng.normal(0, 5.0, m.shape) for m in real]
    assert beat_consistency(noisy, onsets, FPS) > beat_consistency(real, onsets, FPS)


# ----------------------------------------------------------------------------------------------------------
# Real motion capture through the scorer (.npy and .bvh, real folders of .npy + .wav and .bvh + .wav)

TAKES = {"cmu_mocap/13_29.bvh": ("cmu", 1 / 5.644), "reactidle/010_acted.bvh": ("reactidle", 0.01)}
FGD = "{window: 34, stride: 10, feature_dim: 8, channels: [8, 16, 16], steps: 20, batch_size: 32, lr: 1.0e-3, seed: 0}"


def real_pieces(path, map_name: str) -> tuple[list[np.ndarray], list[str]]:
    """The take's positions at 20 fps under the skeleton map `map_name`, cut into 10 s pieces."""
    from omegaconf import OmegaConf

    from gesture_lit.data.prepare import FeatureSettings
    from gesture_lit.workflows.score import read_motion

    maps = OmegaConf.to_container(OmegaConf.load("conf/skeletons.yaml"))
    joints = tuple(maps[map_name][j] for j in UPPER_BODY_JOINTS)
    positions = read_motion(path, FeatureSettings(fps=FPS, joints=joints))
    return [positions[i : i + 200] for i in range(0, len(positions) - 199, 200)], list(joints)


def score_folder(generated, real, tmp_path, capsys, joints) -> tuple[dict, str]:
    from gesture_lit.commands.score import main

    out = tmp_path / f"{generated.name}.json"
    status = main(
        [f"generated={generated}", f"real={real}", f"out={out}", f"metrics.cache_dir={tmp_path / 'fgd'}",
         f"metrics.fgd={FGD}", f"joints=[{','.join(joints)}]"]
    )  # fmt: skip
    printed = capsys.readouterr()
    assert status == 0, printed.err
    return json.loads(out.read_text()), printed.out


@pytest.mark.parametrize("take", list(TAKES))
def test_real_takes_with_speech_timed_to_their_strokes(take, real_data_dir, tmp_path, capsys):
    """A real take (10 s pieces, as .npy beside a constructed WAV whose accents fall on the take's strongest
    stroke ends: tests/timed_speech.py says what is real): the scorer's timing puts the aligned motion above
    the same motion 0.5 s and 1 s late, noise (5 cm) not above it and a still pose at 0; its BC ranks the
    noise first."""
    map_name, cm = TAKES[take]
    pieces, joints = real_pieces(real_data_dir / take, map_name)
    rng = np.random.default_rng(2)
    real = tmp_path / "real"
    real.mkdir()
    for k, piece in enumerate(pieces):
        accents = stroke_accents(piece, FPS, UPPER_BODY_JOINTS, rng)
        write_wav(real / f"piece{k}.wav", voice(accents, len(piece) / FPS, rng))
        np.save(real / f"piece{k}.npy", piece)
    variants = {
        "aligned": pieces,
        "late_half": [played_late(p, 0.5, FPS) for p in pieces],
        "late_one": [played_late(p, 1.0, FPS) for p in pieces],
        "noise": [p + rng.normal(0.0, 5.0 * cm, p.shape) for p in pieces],
        "still": [np.repeat(p[:1], len(p), axis=0) for p in pieces],
    }
    scores, bc = {}, {}
    for name, motions in variants.items():
        folder = tmp_path / name
        folder.mkdir()
        for k, motion in enumerate(motions):
            np.save(folder / f"piece{k}.npy", motion)
        result, printed = score_folder(folder, real, tmp_path, capsys, joints)
        assert any(line.startswith("Timing") for line in printed.splitlines()), printed
        scores[name], bc[name] = result["gesture_metrics"]["timing"], result["gesture_metrics"]["bc"]
    assert scores["aligned"] > 2.0, scores
    assert scores["aligned"] > scores["late_half"] + 1.5 and scores["aligned"] > scores["late_one"] + 1.5, (
        scores
    )
    assert scores["noise"] < scores["aligned"] - 1.5, scores
    assert scores["still"] == 0.0
    assert bc["noise"] > bc["aligned"], bc  # BC: the density of beats


def test_the_scorer_reads_bvh_motion_and_real_speech(real_data_dir, tmp_path, capsys):
    """The CMU ARCTIC recordings (real speech; each sentence is under the 4 s a null needs, so two joined
    make one utterance) beside real CMU motion that ignores them, as .bvh + .wav pairs, generated .bvh and
    .npy: the scorer computes BC and timing for both, and for a real folder of .npy + .wav (where BC used to
    be dropped); the timing of motion that ignores the speech is near 0."""
    import shutil
    import wave

    from gesture_lit.data.bvh import Bvh, load_bvh, save_bvh
    from gesture_lit.data.prepare import FeatureSettings
    from gesture_lit.workflows.score import read_motion

    source = load_bvh(real_data_dir / "cmu_mocap" / "13_29.bvh")
    joints = tuple(UPPER_BODY_JOINTS)  # the CMU map's names are the paper's
    real, generated_bvh, generated_npy, npy_real = (tmp_path / n for n in ("real", "bvh", "npy", "npy_real"))
    for folder in (real, generated_bvh, generated_npy, npy_real):
        folder.mkdir()
    sentences = []
    for name in ("arctic_a0007", "arctic_a0009"):
        with wave.open(str(real_data_dir / "cmu_arctic" / f"{name}.wav"), "rb") as f:
            sentences.append((np.frombuffer(f.readframes(f.getnframes()), "<i2"), f.getframerate()))
    for k, order in enumerate([(0, 1), (1, 0)]):
        samples = np.concatenate([sentences[i][0] for i in order])
        rate = sentences[0][1]
        write_wav(real / f"speech{k}.wav", samples, rate)
        n_frames = int(len(samples) / rate * source.fps)
        motion = source.motion[k * 1500 : k * 1500 + n_frames]
        save_bvh(real / f"speech{k}.bvh", Bvh(source.joints, source.frame_time, motion))
        shutil.copy(real / f"speech{k}.bvh", generated_bvh / f"speech{k}.bvh")
        positions = read_motion(real / f"speech{k}.bvh", FeatureSettings(fps=FPS, joints=joints))
        np.save(generated_npy / f"speech{k}.npy", positions)
        np.save(npy_real / f"speech{k}.npy", positions)
        shutil.copy(real / f"speech{k}.wav", npy_real / f"speech{k}.wav")
    scores = []
    for generated, real_folder in ((generated_bvh, real), (generated_npy, real), (generated_npy, npy_real)):
        result, printed = score_folder(generated, real_folder, tmp_path, capsys, joints)
        standard = result["gesture_metrics"]
        assert 0.0 <= standard["bc"] <= 1.0 and "timing_gain" in standard, standard
        assert any(line.startswith("Timing") for line in printed.splitlines()), printed
        assert abs(standard["timing"]) < 3.0, standard
        scores.append(standard)
    assert scores[2]["timing"] == pytest.approx(scores[1]["timing"])  # the same speech read from .npy's WAV
    assert scores[2]["bc"] == pytest.approx(scores[1]["bc"])


def test_without_a_wav_bc_and_timing_are_left_out_and_said(real_data_dir, tmp_path, capsys):
    from gesture_lit.commands.score import main

    pieces, joints = real_pieces(real_data_dir / "cmu_mocap" / "13_29.bvh", "cmu")
    for folder in ("real", "generated"):
        (tmp_path / folder).mkdir()
        for k, piece in enumerate(pieces):
            np.save(tmp_path / folder / f"piece{k}.npy", piece)
    out = tmp_path / "scores.json"
    status = main(
        [f"generated={tmp_path / 'generated'}", f"real={tmp_path / 'real'}", f"out={out}",
         f"metrics.cache_dir={tmp_path / 'fgd'}", f"metrics.fgd={FGD}"]
    )  # fmt: skip
    printed = capsys.readouterr()
    assert status == 0, printed.err
    standard = json.loads(out.read_text())["gesture_metrics"]
    assert not {"bc", "timing", "timing_gain"} & set(standard) and "fgd" in standard
    assert "BC and timing need the speech and are left out" in printed.err
    assert not any(line.startswith("Timing") for line in printed.out.splitlines())


def test_table_1_has_the_timing_column_and_pairs_it(tmp_path):
    from test_table import metrics_for, write_job

    from gesture_lit.workflows import table

    for seed in range(5):
        for job, (row, override, timing) in enumerate(
            [("Unrolled-CGAN*", "model=unrolled_cgan", 3.0), ("CGAN*", "model=cgan", 1.0)]
        ):
            metrics = metrics_for(row, -100.0, seed=seed)
            metrics["test"]["gesture_metrics"] = {"fgd": 10.0, "bc": 0.6, "timing": timing + 0.1 * seed}
            write_job(tmp_path, 2 * seed + job, [override, f"seed={seed}"], metrics)
    jobs = table.collect_jobs(tmp_path)
    rows = {r["row"]: r for r in table.table_rows(jobs)}
    assert rows["Unrolled-CGAN*"]["timing"] == pytest.approx(3.2)
    found = {
        d.measure: d
        for d in table.paired_differences(jobs)
        if (d.row, d.other) == ("Unrolled-CGAN*", "CGAN*")
    }
    assert found["timing"].mean == pytest.approx(2.0) and found["timing"].verdict == "Unrolled-CGAN* better"
    markdown = table.format_markdown(list(rows.values()), jobs)
    assert "timing (z)" in markdown and "| timing |" in markdown
