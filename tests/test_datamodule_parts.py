"""Scalers, padding, Algorithm-1 batch sampling and the training crop (no files needed)."""

import numpy as np
import pytest
import torch

from gesture_lit.data.batches import pad_collate, split_batch
from gesture_lit.data.datamodule import MinMaxScaler, RandomBatchSampler, crop_sequences


def test_min_max_scaler_maps_training_range_to_minus_one_one_and_inverts():
    rng = np.random.default_rng(0)
    frames = rng.normal(size=(200, 4)) * [1, 10, 0.1, 0] + [0, 5, -3, 7]
    scaler = MinMaxScaler().fit(frames)
    scaled = scaler.transform(frames)
    np.testing.assert_allclose(scaled[:, :3].min(axis=0), -1, atol=1e-12)
    np.testing.assert_allclose(scaled[:, :3].max(axis=0), 1, atol=1e-12)
    np.testing.assert_allclose(scaled[:, 3], 0)  # a constant dimension maps to 0
    np.testing.assert_allclose(scaler.inverse_transform(scaled), frames, atol=1e-9)
    tensor = torch.from_numpy(scaled)
    np.testing.assert_allclose(scaler.inverse_transform(tensor).numpy(), frames, atol=1e-9)
    restored = MinMaxScaler.from_state_dict(scaler.state_dict())
    np.testing.assert_allclose(restored.transform(frames), scaled)


def item(length: int, value: float, name: str) -> dict:
    return {
        "speech": torch.full((length, 6), value),
        "mfcc": torch.full((length, 26), value),
        "motion": torch.full((length, 33), value),
        "name": name,
    }


def test_pad_collate_pads_with_zeros_and_keeps_lengths():
    batch = pad_collate([item(3, 1.0, "a"), item(5, 2.0, "b")])
    assert batch["motion"].shape == (2, 5, 33)
    assert batch["lengths"].tolist() == [3, 5]
    assert batch["names"] == ["a", "b"]
    assert torch.all(batch["speech"][0, 3:] == 0) and torch.all(batch["speech"][0, :3] == 1)


def test_split_batch_trims_each_part_to_its_longest():
    batch = pad_collate([item(3, 1.0, "a"), item(2, 2.0, "b"), item(7, 3.0, "c"), item(4, 4.0, "d")])
    first, second = split_batch(batch, 2)
    assert first["motion"].shape == (2, 3, 33) and second["motion"].shape == (2, 7, 33)
    assert first["names"] == ["a", "b"] and second["lengths"].tolist() == [7, 4]
    with pytest.raises(ValueError, match="3 equal parts"):
        split_batch(batch, 3)


def test_random_batch_sampler_draws_independent_batches_without_repeats_inside_one():
    sampler = RandomBatchSampler(10, batch_size=4, batches_per_iteration=3, iterations_per_epoch=50, seed=1)
    iterations = list(sampler)
    assert len(iterations) == 50 and all(len(ix) == 12 for ix in iterations)
    for ix in iterations:
        for part in (ix[0:4], ix[4:8], ix[8:12]):
            assert len(set(part)) == 4
    counts = np.bincount(np.concatenate(iterations), minlength=10)
    assert counts.min() > 0.6 * counts.mean()  # every sequence is drawn, roughly uniformly
    again = RandomBatchSampler(10, batch_size=4, batches_per_iteration=3, iterations_per_epoch=50, seed=1)
    assert list(again) == iterations
    assert list(sampler) != iterations  # the next epoch continues the random stream


def test_random_batch_sampler_caps_batch_at_corpus_size():
    sampler = RandomBatchSampler(3, batch_size=32)
    assert [sorted(ix) for ix in sampler] == [[0, 1, 2]]


def test_crop_sequences_cuts_training_utterances():
    items = [{k: np.arange(100)[:, None].repeat(2, 1) for k in ("speech", "mfcc", "motion")}]
    crops, names = crop_sequences(items, ["u"], 40)
    assert [len(c["motion"]) for c in crops] == [40, 40, 20]
    assert names == ["u@0", "u@40", "u@80"]
    crops, _ = crop_sequences(items, ["u"], 45)  # remainder of 10 < half a crop is dropped
    assert [len(c["motion"]) for c in crops] == [45, 45]
    short = [{k: np.zeros((10, 2)) for k in ("speech", "mfcc", "motion")}]
    assert len(crop_sequences(short, ["s"], 40)[0][0]["motion"]) == 10


def test_shared_range_scaler_keeps_relative_sizes():
    frames = np.stack([np.linspace(-10, 10, 50), np.linspace(4, 6, 50)], axis=1)
    scaled = MinMaxScaler(shared_range=True).fit(frames).transform(frames)
    np.testing.assert_allclose(scaled[:, 0].min(), -1) and np.testing.assert_allclose(scaled[:, 0].max(), 1)
    np.testing.assert_allclose([scaled[:, 1].min(), scaled[:, 1].max()], [-0.1, 0.1])
    restored = MinMaxScaler.from_state_dict(MinMaxScaler(shared_range=True).fit(frames).state_dict())
    np.testing.assert_allclose(restored.inverse_transform(scaled), frames)


def test_a_range_floor_keeps_a_near_constant_coordinate_at_its_true_size():
    frames = np.stack([np.linspace(0.0, 40.0, 50), np.linspace(95.0, 95.002, 50)], axis=1)  # cm
    stretched = MinMaxScaler().fit(frames).transform(frames)
    assert np.abs(stretched[:, 1]).max() == pytest.approx(1.0)  # 0.002 cm blown up to the full range
    floored = MinMaxScaler(range_floor=1.0).fit(frames)
    scaled = floored.transform(frames)
    assert np.abs(scaled[:, 0]).max() == pytest.approx(1.0)  # a wide coordinate as before
    assert np.ptp(scaled[:, 1]) == pytest.approx(
        0.002 / 0.5, rel=1e-6
    )  # 0.002 cm over a half-range of 0.5 cm
    restored = MinMaxScaler.from_state_dict(floored.state_dict())
    np.testing.assert_allclose(restored.inverse_transform(scaled), frames, atol=1e-9)
