"""The field's standard metrics (FGD, beat consistency, L1 diversity, CCA) and the scorer for any system."""

import numpy as np
import pytest
import torch

from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.eval.beats import alignment_score, beat_consistency, motion_beats, speech_onsets
from gesture_lit.eval.fgd import (
    FgdExtractor,
    FgdSettings,
    frechet_distance,
    frechet_distance_of,
    gaussian_statistics,
    raw_fgd,
    raw_normaliser,
)
from gesture_lit.eval.motion import (
    diversity,
    first_canonical_correlation,
    l1_diversity,
    l1_sample_diversity,
)
from gesture_lit.eval.standard import GestureMetrics

FPS = 20.0
# A small extractor: a few seconds of training, enough to order what the tests order.
TINY_FGD = dict(feature_dim=8, channels=(8, 16, 16), steps=150, batch_size=32)


def smooth_motion(rng, n_frames: int) -> np.ndarray:
    """(T, 33) positions in cm: an upper body whose joints sway on random slow sinusoids."""
    base = np.array(
        [[0, 103, 0], [0, 119, 0], [0, 140, 0], [0, 150, 0], [0, 165, 0], [15, 140, 0], [17, 112, 0],
         [18, 88, 0], [-15, 140, 0], [-17, 112, 0], [-18, 88, 0]], dtype=np.float64
    )  # fmt: skip
    t = np.arange(n_frames)[:, None, None] / FPS
    frequency = rng.uniform(0.2, 1.5, (1, 11, 3))
    phase = rng.uniform(0, 2 * np.pi, (1, 11, 3))
    amplitude = rng.uniform(1.0, 8.0, (1, 11, 3))
    return (base[None] + amplitude * np.sin(2 * np.pi * frequency * t + phase)).reshape(n_frames, -1)


@pytest.fixture(scope="module")
def motions():
    rng = np.random.default_rng(0)
    return {
        "train": [smooth_motion(rng, 160) for _ in range(24)],
        "test": [smooth_motion(rng, 160) for _ in range(16)],
    }


@pytest.fixture(scope="module")
def extractor(motions):
    torch.set_num_threads(1)
    return FgdExtractor.fit(motions["train"], FgdSettings(**TINY_FGD))


# ----------------------------------------------------------------------------------------------------------
# FGD


def test_frechet_distance_matches_the_scipy_formula():
    from scipy.linalg import sqrtm

    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(200, 5)), rng.normal(size=(150, 5)) @ rng.normal(size=(5, 5)) + 1.0
    (mu_1, s_1), (mu_2, s_2) = gaussian_statistics(a), gaussian_statistics(b)
    expected = np.sum((mu_1 - mu_2) ** 2) + np.trace(s_1 + s_2 - 2 * np.real(sqrtm(s_1 @ s_2)))
    assert frechet_distance(mu_1, s_1, mu_2, s_2) == pytest.approx(expected, rel=1e-9)
    # More dimensions than samples: the data-matrix route gives the covariance formula's number.
    wide_a, wide_b = rng.normal(size=(20, 60)), rng.normal(size=(25, 60)) * 2
    direct = frechet_distance(*gaussian_statistics(wide_a), *gaussian_statistics(wide_b))
    assert frechet_distance_of(wide_a, wide_b) == pytest.approx(direct, rel=1e-6)


def test_fgd_of_real_against_itself_is_zero_and_grows_with_noise(motions, extractor):
    real = motions["test"]
    assert extractor.fgd(real, real) == pytest.approx(0.0, abs=1e-6)
    assert raw_fgd(real, real, extractor.normaliser) == pytest.approx(0.0, abs=1e-6)
    rng = np.random.default_rng(2)
    feature, raw = [], []
    for sigma in (0.5, 1.0, 2.0, 4.0, 8.0):  # cm
        noisy = [x + rng.normal(0.0, sigma, x.shape) for x in real]
        feature.append(extractor.fgd(noisy, real))
        raw.append(raw_fgd(noisy, real, extractor.normaliser))
    assert np.all(np.diff(feature) > 0), feature
    assert np.all(np.diff(raw) > 0), raw


def test_the_extractor_is_cached_by_content_and_settings_and_loads_as_data(motions, tmp_path):
    settings = FgdSettings(**{**TINY_FGD, "steps": 5})
    first = FgdExtractor.fit_cached(motions["train"], tmp_path, settings)
    entry = tmp_path / f"{first.key}.pt"
    assert entry.is_file()
    torch.load(entry, weights_only=True)  # plain data: no pickled code
    again = FgdExtractor.fit_cached(motions["train"], tmp_path, settings)
    assert again.facts == first.facts  # read from the cache, not trained again
    assert again.fgd(motions["test"], motions["train"]) == pytest.approx(
        first.fgd(motions["test"], motions["train"]), rel=1e-6
    )
    other_data = FgdExtractor.cache_key(
        FgdExtractor.training_windows(motions["train"][1:], settings), settings, UPPER_BODY_JOINTS
    )
    other_settings = FgdSettings(**{**TINY_FGD, "steps": 6})
    other = FgdExtractor.cache_key(
        FgdExtractor.training_windows(motions["train"], other_settings), other_settings, UPPER_BODY_JOINTS
    )
    assert len({first.key, other_data, other}) == 3


def test_preparing_the_extractor_leaves_torch_s_global_generator_alone(motions, tmp_path):
    """A training run prepares its extractor between seeding and building its model: whether the extractor is
    trained or read from the cache must not change the run's weights and noise."""
    settings = FgdSettings(**{**TINY_FGD, "steps": 5})
    for _ in ("trained", "loaded from the cache"):
        torch.manual_seed(123)
        expected = torch.rand(4)
        torch.manual_seed(123)
        FgdExtractor.fit_cached(motions["train"], tmp_path, settings)
        assert torch.equal(torch.rand(4), expected)


# ----------------------------------------------------------------------------------------------------------
# Beat consistency


def beat_motion(beat_times, n_frames: int) -> np.ndarray:
    """(T, 33): the right hand swings up and down between consecutive `beat_times`, easing in and out
    (a half cosine), so it stops exactly at each beat and nowhere else; the rest of the body holds still."""
    motion = np.repeat(smooth_motion(np.random.default_rng(3), 1), n_frames, axis=0)
    t = np.arange(n_frames) / FPS
    beats = np.asarray(beat_times)
    segment = np.clip(np.searchsorted(beats, t, side="right") - 1, 0, len(beats) - 2)
    phase = np.clip((t - beats[segment]) / (beats[segment + 1] - beats[segment]), 0.0, 1.0)
    eased = (1 - np.cos(np.pi * phase)) / 2
    height = np.where(segment % 2 == 0, eased, 1 - eased) * 20.0  # cm
    hand = UPPER_BODY_JOINTS.index("RightHand")
    motion[:, 3 * hand + 1] += height
    return motion


def onset_energy(onset_times, n_frames: int) -> np.ndarray:
    """(T,) an energy contour of syllables: a jump at each onset, then a decay."""
    t = np.arange(n_frames) / FPS
    energy = np.full(n_frames, 0.1)
    for onset in onset_times:
        energy = np.maximum(energy, np.where(t >= onset, np.exp(-(t - onset) / 0.15), 0.0))
    return energy


def test_speech_onsets_find_the_syllables_of_an_energy_contour():
    onsets = [0.5, 1.7, 2.6, 3.9, 5.1]
    found = speech_onsets(onset_energy(onsets, 140), FPS)
    assert len(found) == len(onsets)
    assert np.max(np.abs(found - onsets)) <= 1.0 / FPS


def test_bc_of_beats_on_the_onsets_beats_the_same_motion_shifted_by_half_a_second():
    rng = np.random.default_rng(4)
    onsets = np.cumsum(rng.uniform(0.8, 1.6, 8)) + 0.3
    n_frames = int((onsets[-1] + 1.5) * FPS)
    energy = onset_energy(onsets, n_frames)
    motion = beat_motion([0.0, *onsets, n_frames / FPS], n_frames)  # it swings from the start to the end
    shift = int(0.5 * FPS)
    shifted = np.concatenate([np.repeat(motion[:1], shift, axis=0), motion[:-shift]])
    detected = [speech_onsets(energy, FPS)]
    aligned, late = beat_consistency([motion], detected, FPS), beat_consistency([shifted], detected, FPS)
    assert aligned > 0.9
    assert aligned > late + 0.2, (aligned, late)
    beats = motion_beats(motion, FPS)
    assert np.all(np.min(np.abs(beats[:, None] - onsets[None]), axis=0) <= 1.0 / FPS)  # one on each stroke


def test_alignment_score_edge_cases():
    assert np.isnan(alignment_score([], [1.0]))
    assert alignment_score([1.0], []) == 0.0
    assert alignment_score([1.0, 2.0], [1.0, 2.0]) == pytest.approx(1.0)
    assert alignment_score([1.0], [1.3], sigma_s=0.3) == pytest.approx(np.exp(-0.5))
    with pytest.raises(ValueError, match="sigma_s"):
        alignment_score([1.0], [1.0], sigma_s=0.0)


# ----------------------------------------------------------------------------------------------------------
# Diversity and CCA


def test_diversity_of_a_deterministic_model_is_zero(motions, extractor):
    motion = motions["test"][0]
    assert diversity([motion, motion.copy(), motion.copy()]) == 0.0
    assert l1_sample_diversity([motion, motion.copy()]) == 0.0
    assert l1_sample_diversity([motion, motion + 1.0]) == pytest.approx(33 * 0.5)
    assert l1_diversity([np.repeat(motion[:1], 50, axis=0)]) == pytest.approx(0.0, abs=1e-9)  # one held pose
    metrics = GestureMetrics(fgd=TINY_FGD).use_extractor(extractor, FPS)
    deterministic = {seed: [m.copy() for m in motions["test"]] for seed in range(3)}
    assert metrics.score(deterministic, motions["test"])["l1_sample_diversity"] == pytest.approx(
        0.0, abs=1e-9
    )
    rng = np.random.default_rng(5)
    noisy = {seed: [m + rng.normal(0, 1.0, m.shape) for m in motions["test"]] for seed in range(3)}
    assert metrics.score(noisy, motions["test"])["l1_sample_diversity"] > 1.0


def test_first_canonical_correlation():
    rng = np.random.default_rng(6)
    x = rng.normal(size=(400, 6))
    assert first_canonical_correlation(x, x @ rng.normal(size=(6, 4))) == pytest.approx(1.0)
    unrelated = first_canonical_correlation(x, rng.normal(size=(400, 4)))
    assert 0.0 < unrelated < 0.35
    assert first_canonical_correlation(x, np.ones((400, 3))) == 0.0  # a constant set


# ----------------------------------------------------------------------------------------------------------
# The embedded corpus: the true sampler ranks above a time-shuffled version of it


@pytest.fixture(scope="module")
def tiny_corpus(tmp_path_factory):
    """Corpus version 2's motion: with 16 training takes and a 300-step toy extractor, version 3's per-take
    postures dominate the toy FGD and it no longer separates the true sampler from its block-shuffled copy
    (54.16 against 53.67; docs/corpus.md), while version 2's near-still torso leaves the gestures to it."""
    from gesture_lit.data.synthetic import generate_corpus

    return generate_corpus(
        tmp_path_factory.mktemp("corpus") / "synthetic",
        version=2,
        n_train=16,
        n_dev=1,
        n_test=8,
        min_duration_s=6.0,
        max_duration_s=10.0,
        progress=False,
    )


def block_shuffled(motion: np.ndarray, rng, block: int = 20) -> np.ndarray:
    """The same frames in 1-s blocks of a random order: each block intact, the timing against speech lost."""
    blocks = [motion[start : start + block] for start in range(0, len(motion), block)]
    return np.concatenate([blocks[i] for i in rng.permutation(len(blocks))])


@pytest.mark.slow
def test_fgd_and_bc_rank_the_true_sampler_above_a_time_shuffled_version(tiny_corpus):
    import json

    from gesture_lit.data.corpus import TakeuchiCorpus
    from gesture_lit.data.prepare import FeatureSettings, extract_utterance
    from gesture_lit.data.synthetic import sample_motion

    settings = FeatureSettings(fps=FPS, joints=tuple(UPPER_BODY_JOINTS))
    splits = TakeuchiCorpus(tiny_corpus).splits()
    train = [extract_utterance(u, settings) for u in splits.train]
    test = [extract_utterance(u, settings) for u in splits.test]
    real = [item["motion"].astype(np.float64) for item in test]
    energies = [item["speech"][:, 0].astype(np.float64) for item in test]
    true = {}
    for seed in range(2):
        true[seed] = []
        for u, motion in zip(splits.test, real):
            plan = json.loads(u.bvh.with_suffix(".json").read_text())
            bvh, _ = sample_motion(plan, seed=100 + seed, fps=FPS)
            positions = bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)]
            positions = positions.reshape(len(positions), -1)[: len(motion)]
            true[seed].append(
                np.concatenate([positions, np.repeat(positions[-1:], len(motion) - len(positions), 0)])
            )
    rng = np.random.default_rng(7)
    shuffled = {seed: [block_shuffled(m, rng) for m in motions] for seed, motions in true.items()}
    torch.set_num_threads(1)
    metrics = GestureMetrics(fgd={**TINY_FGD, "steps": 300}).prepare(
        [item["motion"].astype(np.float64) for item in train], FPS
    )
    true_scores = metrics.score(true, real, energies)
    shuffled_scores = metrics.score(shuffled, real, energies)
    assert true_scores["fgd"] < shuffled_scores["fgd"]
    assert true_scores["fgd_raw"] < shuffled_scores["fgd_raw"]
    assert true_scores["bc"] > shuffled_scores["bc"]
    assert true_scores["l1_diversity"] == pytest.approx(shuffled_scores["l1_diversity"])  # same frames


def test_raw_normaliser_floors_constant_dimensions():
    frames = np.zeros((10, 6))
    frames[:, 0] = np.arange(10)
    mean, std = raw_normaliser([frames])
    assert std[1] == pytest.approx(0.01 * std[0])


# ----------------------------------------------------------------------------------------------------------
# The scorer: bad input is one line naming the file


def run_score(arguments, capsys) -> tuple[int, str]:
    from gesture_lit.commands.score import main

    status = main(arguments)
    return status, capsys.readouterr().err


@pytest.fixture
def test_motions(tiny_corpus, tmp_path):
    """The tiny corpus's real test motions written as generated .npy files named by the speech stems."""
    from gesture_lit.data.prepare import FeatureSettings
    from gesture_lit.workflows.score import list_real, read_motion

    settings = FeatureSettings(fps=FPS, joints=tuple(UPPER_BODY_JOINTS))
    folder = tmp_path / "generated"
    folder.mkdir()
    for name, bvh, _ in list_real(tiny_corpus, "test"):
        np.save(folder / f"{name}.npy", read_motion(bvh, settings))
    return folder


@pytest.mark.slow
def test_the_scorer_names_the_file_of_bad_input(tiny_corpus, test_motions, capsys):
    common = [f"real={tiny_corpus}", f"out={test_motions.parent / 'scores.json'}"]
    files = sorted(test_motions.glob("*.npy"))

    np.save(files[0], np.zeros((50, 30)))  # 10 joints: another joint set
    status, error = run_score([f"generated={test_motions}", *common], capsys)
    assert status == 2 and files[0].name in error and "joint set" in error

    np.save(files[0], np.concatenate([np.load(files[1])] * 3))  # three times too many frames
    status, error = run_score([f"generated={test_motions}", *common], capsys)
    assert status == 2 and files[0].name in error

    stranger = test_motions / "audio9999.npy"
    np.save(stranger, np.load(files[1]))
    status, error = run_score([f"generated={test_motions}", *common], capsys)
    assert status == 2 and stranger.name in error and "no real utterance" in error

    stranger.unlink()
    files[0].unlink()  # a real utterance without generated motion
    status, error = run_score([f"generated={test_motions}", *common], capsys)
    assert status == 2 and files[0].stem in error and str(test_motions) in error
    assert not (test_motions.parent / "scores.json").exists()


def test_the_scorer_names_a_real_recording_that_does_not_fit(
    tiny_corpus, test_motions, real_data_dir, capsys
):
    import shutil

    first = sorted(test_motions.glob("*.npy"))[0]
    other = first.with_suffix(".bvh")  # a CMU recording given as the generated motion of one utterance
    shutil.copy(real_data_dir / "cmu_mocap" / "13_29.bvh", other)
    first.unlink()
    status, error = run_score([f"generated={test_motions}", f"real={tiny_corpus}"], capsys)
    assert status == 2 and other.name in error, error


@pytest.mark.slow
def test_the_scorer_scores_real_motion_as_the_ground_truth(tiny_corpus, test_motions, tmp_path, capsys):
    import json

    out = tmp_path / "scores.json"
    fgd = "{window: 34, stride: 10, feature_dim: 8, channels: [8, 16, 16], steps: 50, batch_size: 32, lr: 1.0e-3, seed: 0}"
    status, error = run_score(
        [f"generated={test_motions}", f"real={tiny_corpus}", f"reference={tiny_corpus}", f"out={out}",
         f"metrics.cache_dir={tmp_path / 'fgd'}", f"metrics.fgd={fgd}"],
        capsys,
    )  # fmt: skip
    assert status == 0, error
    scores = json.loads(out.read_text())
    assert scores["gesture_metrics"]["fgd"] == pytest.approx(0.0, abs=1e-6)
    assert scores["gesture_metrics"]["cca"] == pytest.approx(1.0)
    assert 0.0 < scores["gesture_metrics"]["bc"] <= 1.0
    assert scores["fgd_extractor"]["key"] == scores["gesture_metrics"]["fgd_extractor"]
    assert np.isfinite(scores["kde_mean"]) and scores["n_sequences"] == 8


@pytest.mark.slow
def test_the_scorer_reads_another_skeleton_by_its_map(tiny_corpus, tmp_path, capsys):
    """Real and generated BVH files whose nodes carry Blender rigify's names: skeleton=auto finds the rigify
    map and scores them as the same motion under the paper's names; naming the paper's map is one error that
    lists the closest names."""
    import json
    import shutil

    from long_takes import with_node_names
    from omegaconf import OmegaConf

    from gesture_lit.workflows.score import list_real

    rigify = OmegaConf.to_container(OmegaConf.load("conf/skeletons.yaml"))["rigify"]
    paired = tmp_path / "paired"
    paired.mkdir()
    for name, bvh, wav in list_real(tiny_corpus, "test")[:4]:
        shutil.copy(bvh, paired / f"{name}.bvh")
        shutil.copy(wav, paired / f"{name}.wav")
    real = with_node_names(paired, tmp_path / "real", "rigify")
    generated = tmp_path / "generated"
    generated.mkdir()
    for path in real.glob("*.bvh"):
        shutil.copy(path, generated / path.name)
    out = tmp_path / "scores.json"
    fgd = "{window: 34, stride: 10, feature_dim: 8, channels: [8, 16, 16], steps: 20, batch_size: 32, lr: 1.0e-3, seed: 0}"
    common = [f"generated={generated}", f"real={real}", f"out={out}", f"metrics.cache_dir={tmp_path / 'fgd'}",
              f"metrics.fgd={fgd}"]  # fmt: skip
    status, error = run_score([*common, "skeleton=auto"], capsys)
    assert status == 0, error
    scores = json.loads(out.read_text())
    assert scores["joints"] == [rigify[j] for j in UPPER_BODY_JOINTS]
    assert scores["gesture_metrics"]["fgd"] == pytest.approx(0.0, abs=1e-6)
    assert np.isfinite(scores["kde_mean"]) and scores["n_sequences"] == 4
    out.unlink()
    status, error = run_score([*common, "skeleton=paper"], capsys)
    assert status == 2 and "Spine -> Spine (closest:" in error and "spine.001" in error, error
    assert not out.exists()


# ----------------------------------------------------------------------------------------------------------
# Crafted files: one line naming the file, nothing allocated for what a header claims (issue 34, 9 and 13)


def test_a_file_that_is_not_an_extractor_is_named_in_one_line_and_a_cached_one_is_trained_again(
    motions, tmp_path
):
    """Issue 34, 9: a .pt holding a list, disallowed globals or an unknown settings key gave AttributeError,
    UnpicklingError or TypeError, and the same file in the FGD cache crashed train.py and stayed."""
    import argparse

    settings = FgdSettings(**{**TINY_FGD, "steps": 5})
    good = FgdExtractor.fit_cached(motions["train"], tmp_path / "made", settings)
    entry = torch.load(tmp_path / "made" / f"{good.key}.pt", weights_only=True)
    crafted = {
        "a list": [1, 2, 3],
        "other globals": {**entry, "settings": argparse.Namespace(window=34)},
        "an unknown settings key": {**entry, "settings": {**entry["settings"], "bogus": 1}},
        "other weights": {**entry, "n_values": 3},
        "no key": {k: v for k, v in entry.items() if k != "key"},
    }
    cache = tmp_path / "cache"
    cache.mkdir()
    cached = cache / f"{good.key}.pt"
    for what, content in crafted.items():
        torch.save(content, cached)
        with pytest.raises(ValueError) as error:  # ExtractorError
            FgdExtractor.load(cached)
        message = str(error.value)
        assert message.startswith(f"{cached}: ") and "\n" not in message, what
        assert FgdExtractor.fit_cached(motions["train"], cache, settings).key == good.key
        assert FgdExtractor.load(cached).key == good.key, what  # replaced by the extractor trained again


def test_a_npy_header_is_checked_before_anything_is_allocated(tmp_path):
    """Issue 34, 13: a 5 KB .npy whose header claims shape (10000000000, 33) asked for 1.2 TiB; and rough
    edges: a complex array lost its imaginary part, a bool one was "a different joint set"."""
    from gesture_lit.data.prepare import FeatureSettings
    from gesture_lit.workflows.score import ScoreError, read_motion

    settings = FeatureSettings(fps=FPS, joints=tuple(UPPER_BODY_JOINTS))
    huge = tmp_path / "huge.npy"
    with open(huge, "wb") as handle:
        header = {"descr": "<f8", "fortran_order": False, "shape": (10_000_000_000, 33)}
        np.lib.format.write_array_header_1_0(handle, header)
        handle.write(b"\0" * 5000)
    with pytest.raises(
        ScoreError, match=r"huge.npy: its header claims shape \(10000000000, 33\) \(2640000000000 "
    ):
        read_motion(huge, settings)
    for name, array, what in (
        ("complex.npy", np.zeros((40, 33), complex), "complex128 values, expected real numbers"),
        ("bool.npy", np.zeros((40, 33), bool), "bool values, expected real numbers"),
    ):
        np.save(tmp_path / name, array)
        with pytest.raises(ScoreError, match=f"{name}: an array of {what}"):
            read_motion(tmp_path / name, settings)
    np.save(tmp_path / "fine.npy", np.ones((40, 33), np.float32))
    assert read_motion(tmp_path / "fine.npy", settings).shape == (40, 33)


def test_a_bvh_whose_frame_time_gives_days_of_motion_is_refused_before_resampling(tmp_path, monkeypatch):
    """Issue 34, 13: Frame Time 1e6 made the scorer allocate 7.45 GiB (resampled to 20 fps) before failing."""
    import gesture_lit.workflows.score as score
    from gesture_lit.data.prepare import FeatureSettings

    def no_resampling(*args, **kwargs):
        raise AssertionError("resampled")

    monkeypatch.setattr(score, "resample", no_resampling)
    bvh = tmp_path / "slow.bvh"
    bvh.write_text(
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n\tEnd Site\n\t{\n"
        "\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 1e6\n0 0 0\n1 1 1\n"
    )
    with pytest.raises(score.ScoreError, match=r"slow.bvh: 2 frames at Frame Time 1e\+06 s last 278 hours"):
        score.read_motion(bvh, FeatureSettings(fps=FPS, joints=("Hips",)))
