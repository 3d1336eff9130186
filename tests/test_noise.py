"""Tests for gesture_lit.models.noise: Algorithm 2 chunk structure, seeding, repeat statistics, argument checks."""

import math

import numpy as np
import pytest
import torch

from gesture_lit.models.noise import make_noise, repeat_noise, variating_noise, variating_noise_batch


def seeded(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def chunk_vectors(z: torch.Tensor, F: int) -> list[torch.Tensor]:
    """Split a (T, d) noise sequence into its chunks of F frames (the last one possibly shorter)."""
    return list(torch.split(z, F, dim=0))


def repeat_flags(z: torch.Tensor, F: int) -> list[bool]:
    """For each chunk boundary: True where the chunk reuses the previous chunk's vector."""
    chunks = chunk_vectors(z, F)
    return [torch.equal(a[0], b[0]) for a, b in zip(chunks[:-1], chunks[1:], strict=True)]


@pytest.mark.parametrize(
    ("n_frames", "F"), [(100, 40), (120, 40), (37, 5), (7, 1), (3, 40), (41, 40), (1, 1)]
)
def test_chunk_structure(n_frames: int, F: int):
    noise_dim = 6
    z = variating_noise(n_frames, noise_dim, F, p_repeat=0.5, generator=seeded(n_frames))
    assert z.shape == (n_frames, noise_dim)
    chunks = chunk_vectors(z, F)
    assert len(chunks) == math.ceil(n_frames / F)
    # last chunk is cut to fit T
    assert chunks[-1].shape[0] == n_frames - (len(chunks) - 1) * F
    # within a chunk every frame is the same vector
    for chunk in chunks:
        assert torch.equal(chunk, chunk[:1].expand_as(chunk))
    # the vector can only change at multiples of F
    for t in range(1, n_frames):
        if t % F != 0:
            assert torch.equal(z[t], z[t - 1]), f"noise changed at frame {t}, not a chunk boundary"
    # consecutive chunks are the same vector or entirely different (a fresh draw), never partially equal
    for a, b in zip(chunks[:-1], chunks[1:], strict=True):
        assert torch.equal(a[0], b[0]) or bool((a[0] != b[0]).all())


def test_both_outcomes_occur_at_boundaries():
    flags = repeat_flags(variating_noise(400, 4, 10, 0.5, generator=seeded(0)), 10)
    assert any(flags) and not all(flags)


def test_seeded_determinism():
    a = variating_noise(200, 8, 15, 0.4, generator=seeded(123))
    b = variating_noise(200, 8, 15, 0.4, generator=seeded(123))
    c = variating_noise(200, 8, 15, 0.4, generator=seeded(124))
    assert torch.equal(a, b)
    assert not torch.equal(a, c)

    lengths = torch.tensor([30, 55, 12])
    for kind in ("repeat", "variating"):
        x = make_noise(kind, lengths, 5, 10, 0.5, generator=seeded(7))
        y = make_noise(kind, lengths, 5, 10, 0.5, generator=seeded(7))
        assert torch.equal(x, y)


@pytest.mark.parametrize("p_repeat", [0.5, 0.2])
def test_repeat_fraction_matches_p(p_repeat: float):
    """Fraction of repeating boundaries is within 4 binomial standard errors of p_repeat."""
    gen = seeded(2021)
    flags: list[bool] = []
    for _ in range(50):
        # 100 chunks -> 99 boundaries per draw; cut last chunk (T not a multiple of F) on purpose
        flags += repeat_flags(variating_noise(398, 2, 4, p_repeat, generator=gen), 4)
    n = len(flags)
    assert n == 50 * 99
    fraction = sum(flags) / n
    se = math.sqrt(p_repeat * (1 - p_repeat) / n)
    assert abs(fraction - p_repeat) < 4 * se, f"repeat fraction {fraction:.4f} vs p={p_repeat} (SE {se:.4f})"


def test_fresh_vectors_are_standard_normal():
    gen = seeded(5)
    z = torch.cat([variating_noise(50, 16, 10, 0.0, generator=gen)[::10] for _ in range(100)])  # 500 x 16
    values = z.flatten()
    n = values.numel()
    assert abs(values.mean().item()) < 4 / math.sqrt(n)
    # var of the sample variance of N(0,1) is about 2 / n
    assert abs(values.var().item() - 1.0) < 4 * math.sqrt(2 / n)


def test_p_zero_every_chunk_fresh():
    z = variating_noise(100, 4, 10, p_repeat=0.0, generator=seeded(1))
    flags = repeat_flags(z, 10)
    assert len(flags) == 9 and not any(flags)
    starts = z[::10]
    assert torch.unique(starts, dim=0).shape[0] == 10


def test_p_one_single_vector():
    z = variating_noise(123, 4, 10, p_repeat=1.0, generator=seeded(1))
    assert torch.equal(z, z[:1].expand_as(z))


def test_short_sequence_is_one_chunk():
    z = variating_noise(5, 3, 40, 0.0, generator=seeded(2))
    assert torch.equal(z, z[:1].expand_as(z))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"F": 0}, "F must be"),
        ({"F": -3}, "F must be"),
        ({"F": 2.5}, "F must be"),
        ({"p_repeat": -0.1}, "p_repeat"),
        ({"p_repeat": 1.01}, "p_repeat"),
        ({"p_repeat": float("nan")}, "p_repeat"),
        ({"n_frames": 0}, "n_frames"),
        ({"n_frames": -1}, "n_frames"),
        ({"noise_dim": 0}, "noise_dim"),
    ],
)
def test_variating_noise_bad_args(kwargs: dict, message: str):
    args = {"n_frames": 20, "noise_dim": 4, "F": 5, "p_repeat": 0.5} | kwargs
    with pytest.raises(ValueError, match=message):
        variating_noise(**args)


def test_variating_noise_batch():
    lengths = torch.tensor([25, 7, 40])
    z = variating_noise_batch(lengths, 3, F=8, p_repeat=0.5, generator=seeded(3))
    assert z.shape == (3, 40, 3)
    for i, n in enumerate(lengths.tolist()):
        assert torch.equal(z[i, n:], torch.zeros_like(z[i, n:]))
        real = z[i, :n]
        assert (real != 0).all()
        for chunk in chunk_vectors(real, 8):
            assert torch.equal(chunk, chunk[:1].expand_as(chunk))
    # sequences get independent noise
    assert not torch.equal(z[0, 0], z[2, 0])

    wide = variating_noise_batch([3, 5], 2, 2, 0.5, generator=seeded(0), max_len=9)
    assert wide.shape == (2, 9, 2)
    assert torch.equal(wide[:, 5:], torch.zeros(2, 4, 2))
    with pytest.raises(ValueError, match="max_len"):
        variating_noise_batch([3, 5], 2, 2, 0.5, max_len=4)
    with pytest.raises(ValueError, match=r"lengths\[1\]"):
        variating_noise_batch([3, 0], 2, 2, 0.5)
    with pytest.raises(ValueError, match="empty"):
        variating_noise_batch([], 2, 2, 0.5)


def test_repeat_noise():
    z = repeat_noise(4000, 2, generator=seeded(11))
    assert z.shape == (4000, 2)
    assert torch.equal(z, repeat_noise(4000, 2, generator=seeded(11)))
    assert abs(z.mean().item()) < 4 / math.sqrt(z.numel())
    assert abs(z.std().item() - 1.0) < 4 * math.sqrt(1 / (2 * z.numel()))
    with pytest.raises(ValueError, match="batch_size"):
        repeat_noise(0, 2)


def test_make_noise_dispatch():
    lengths = torch.tensor([12, 30])
    assert make_noise("repeat", lengths, 10).shape == (2, 10)
    v = make_noise("variating", lengths, 10, F=5, p_repeat=0.0, generator=seeded(0))
    assert v.shape == (2, 30, 10)
    assert len(repeat_flags(v[1], 5)) == 5 and not any(repeat_flags(v[1], 5))
    with pytest.raises(ValueError, match="repeat, variating"):
        make_noise("gaussian", lengths, 10)


def test_one_integer_check_serves_noise_kde_and_the_commands():
    from gesture_lit.eval.kde import kde_log_likelihood
    from gesture_lit.infra.checks import check_integer

    assert check_integer(np.int64(3), "n") == 3 and check_integer(-2, "seed", None) == -2
    for bad in (0, 1.0, True, "2"):
        with pytest.raises(ValueError, match=r"^noise.py: n_frames must be an integer >= 1, got "):
            variating_noise(bad, 4)
    with pytest.raises(ValueError, match=r"^n_sequences must be an integer >= 1, got 0$"):
        kde_log_likelihood(np.zeros((4, 2)), np.zeros((4, 2)), n_sequences=0)
    with pytest.raises(KeyError, match="seed must be an integer, got 'x'"):
        check_integer("x", "seed", None, error=KeyError)
