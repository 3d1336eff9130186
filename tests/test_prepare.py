"""The WAV + BVH -> aligned 20 fps features pipeline, its cache, and the data module on a tiny corpus."""

import numpy as np
import pytest
import torch

from gesture_lit.data import prepare
from gesture_lit.data.corpus import SyntheticCorpus
from gesture_lit.data.datamodule import GestureDataModule
from gesture_lit.data.prepare import FeatureCache, FeatureSettings, extract_utterance, load_features
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS

TINY = dict(n_train=4, n_dev=2, n_test=2, min_duration_s=2.0, max_duration_s=3.0)


@pytest.fixture(scope="module")
def tiny_splits(shared_cache):
    return SyntheticCorpus(shared_cache / "synthetic", **TINY).splits()


SETTINGS = FeatureSettings(joints=tuple(UPPER_BODY_JOINTS))


def test_extracted_features_are_aligned_at_20_fps(tiny_splits):
    utterance = tiny_splits.train[0]
    features = extract_utterance(utterance, SETTINGS)
    n = len(features["motion"])
    assert features["speech"].shape == (n, 6)
    assert features["mfcc"].shape == (n, 26)
    assert features["motion"].shape == (n, 33)
    assert all(np.isfinite(a).all() and a.dtype == np.float32 for a in features.values())
    import parselmouth

    duration = parselmouth.Sound(str(utterance.wav)).duration
    assert abs(n / 20.0 - duration) < 0.1  # 20 frames per second of speech


def test_both_resampling_methods_give_the_same_frame_count_within_one(tiny_splits):
    utterance = tiny_splits.train[0]
    interpolated = extract_utterance(utterance, SETTINGS)
    paper = extract_utterance(
        utterance, FeatureSettings(joints=tuple(UPPER_BODY_JOINTS), resample_method="paper")
    )
    assert abs(len(interpolated["motion"]) - len(paper["motion"])) <= 1


def test_second_run_is_a_cache_hit(tiny_splits, tmp_path, monkeypatch):
    cache = FeatureCache(tmp_path)
    first, extracted = load_features(tiny_splits.train, SETTINGS, cache, progress=False)
    assert extracted == len(tiny_splits.train)
    assert len(list(tmp_path.glob("*.npz"))) == len(tiny_splits.train)

    def fail(*args, **kwargs):
        raise AssertionError("extraction ran on a cache hit")

    monkeypatch.setattr(prepare, "extract_utterance", fail)
    second, extracted = load_features(tiny_splits.train, SETTINGS, cache, progress=False)
    assert extracted == 0
    for a, b in zip(first, second):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])


def test_changed_settings_miss_the_cache(tiny_splits, tmp_path):
    cache = FeatureCache(tmp_path)
    utterance = tiny_splits.train[0]
    assert cache.key(utterance, SETTINGS) != cache.key(utterance, FeatureSettings(joints=("Head",)))
    assert cache.key(utterance, SETTINGS) != cache.key(tiny_splits.train[1], SETTINGS)


def test_interrupted_write_leaves_no_entry(tmp_path, monkeypatch):
    cache = FeatureCache(tmp_path)
    arrays = {k: np.ones((5, 3), np.float32) for k in ("speech", "mfcc", "motion")}

    def savez_then_crash(file, **kwargs):
        file.write(b"PK\x03\x04 partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", savez_then_crash)
    with pytest.raises(KeyboardInterrupt):
        cache.save("abc", arrays)
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []
    assert cache.load("abc") is None
    cache.save("abc", arrays)
    np.testing.assert_array_equal(cache.load("abc")["motion"], arrays["motion"])


def test_corrupt_entry_is_ignored_and_removed(tmp_path):
    cache = FeatureCache(tmp_path)
    cache.path("bad").write_bytes(b"not an npz")
    assert cache.load("bad") is None
    assert not cache.path("bad").exists()


def test_datamodule_scales_with_training_statistics_and_batches(shared_cache):
    corpus = SyntheticCorpus(shared_cache / "synthetic", **TINY)
    datamodule = GestureDataModule(
        corpus,
        shared_cache / "features",
        UPPER_BODY_JOINTS,
        batch_size=3,
        batches_per_iteration=2,
        progress=False,
    )
    datamodule.prepare_data()
    datamodule.setup()
    train_frames = np.concatenate([datamodule.datasets["train"].items[i]["motion"] for i in range(4)])
    np.testing.assert_allclose(train_frames.min(axis=0), -1, atol=1e-5)
    np.testing.assert_allclose(train_frames.max(axis=0), 1, atol=1e-5)
    batch = next(iter(datamodule.train_dataloader()))
    assert batch["motion"].shape[0] == 6 and batch["speech"].shape[2] == 6
    assert batch["lengths"].dtype == torch.long
    dev = next(iter(datamodule.val_dataloader()))
    assert dev["names"] == [u.name for u in datamodule.splits.dev]
    # inverse scaling gives the extracted file units back
    real = datamodule.features["dev"][0]["motion"]
    restored = datamodule.unscale_motion(dev["motion"][0, : dev["lengths"][0]].double()).numpy()
    np.testing.assert_allclose(restored, real, atol=1e-3)
    # the pose statistics are of the scaled training poses; the change is taken within each sequence
    stats = datamodule.pose_statistics()
    np.testing.assert_allclose(stats["mean"], train_frames.mean(axis=0), atol=1e-6)
    changes = np.concatenate(
        [np.diff(datamodule.datasets["train"].items[i]["motion"], axis=0) for i in range(4)]
    )
    np.testing.assert_allclose(stats["velocity_std"], changes.std(axis=0), rtol=1e-5)
    # scalers survive a checkpoint round trip
    state = datamodule.state_dict()
    other = GestureDataModule(corpus, shared_cache / "features", UPPER_BODY_JOINTS, progress=False)
    other.load_state_dict(state)
    np.testing.assert_allclose(other.scalers["motion"].data_min, datamodule.scalers["motion"].data_min)


@pytest.mark.parametrize(
    "spoil, problem",
    [
        (lambda a: a["motion"].__setitem__((3, 4), np.nan), "motion is not finite (first at frame 3)"),
        (lambda a: a.__setitem__("motion", a["motion"][:, :30]), "motion has 30 columns, expected 33"),
        (lambda a: a.__setitem__("mfcc", a["mfcc"][:-2]), "frame counts"),
    ],
    ids=["nan motion", "30 motion columns", "lengths differ"],
)
def test_a_cache_entry_that_is_not_valid_features_is_extracted_again(
    tiny_splits, tmp_path, spoil, problem, caplog
):
    cache = FeatureCache(tmp_path)
    utterance = tiny_splits.train[0]
    (good,), _ = load_features([utterance], SETTINGS, cache, progress=False)
    bad = {k: v.copy() for k, v in good.items()}
    spoil(bad)
    key = cache.key(utterance, SETTINGS)
    cache.save(key, bad)  # a valid .npz holding bad features (a bug, a disk error inside the data)
    with caplog.at_level("WARNING", logger="gesture_lit.data.prepare"):
        (again,), extracted = load_features([utterance], SETTINGS, cache, progress=False)
    assert extracted == 1
    for name in good:
        np.testing.assert_array_equal(again[name], good[name])
    (line,) = [r.getMessage() for r in caplog.records]
    assert str(cache.path(key)) in line and problem in line
    assert cache.load(key, SETTINGS) is not None  # the entry was written again, whole
