"""Noise inputs z for the generator (Wu et al., Electronics 2021).

Two kinds:

* "repeat": one standard-normal vector per sequence, which the generator repeats over every frame.
* "variating" (Algorithm 2 of the paper): the T frames are cut into chunks of F frames; the first chunk gets
  a fresh z, each later chunk keeps the previous chunk's z with probability p_repeat and draws a fresh one
  otherwise; the last chunk is cut to fit T. The gestures can then change character every F frames
  (F = 40 frames = 2 s at 20 fps by default) while staying consistent within a chunk.

All sampling goes through an optional `torch.Generator`, so a seeded generator gives identical noise.
"""

import math
from collections.abc import Sequence
from numbers import Real

import torch

from gesture_lit.infra.checks import check_integer

NOISE_KINDS = ("repeat", "variating")


def _sample_device(generator: torch.Generator | None, device: torch.device | str | None) -> torch.device:
    # A torch.Generator can only drive sampling on its own device; results are moved afterwards.
    if generator is not None:
        return generator.device
    return torch.device(device) if device is not None else torch.device("cpu")


def _check_probability(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not 0.0 <= value <= 1.0:
        raise ValueError(f"noise.py: {name} must be a probability in [0, 1], got {value!r}")
    return float(value)


def repeat_noise(
    batch_size: int,
    noise_dim: int,
    generator: torch.Generator | None = None,
    device: torch.device | str | None = None,
) -> torch.Tensor:
    """(batch_size, noise_dim) standard-normal noise: one z per sequence, repeated over time by the model."""
    batch_size = check_integer(batch_size, "batch_size", where="noise.py")
    noise_dim = check_integer(noise_dim, "noise_dim", where="noise.py")
    z = torch.randn(batch_size, noise_dim, generator=generator, device=_sample_device(generator, device))
    return z.to(device) if device is not None else z


def variating_noise(
    n_frames: int,
    noise_dim: int,
    F: int = 40,
    p_repeat: float = 0.5,
    generator: torch.Generator | None = None,
    device: torch.device | str | None = None,
) -> torch.Tensor:
    """Chunked noise sequence of Algorithm 2: (n_frames, noise_dim).

    Args:
        n_frames: T, number of frames (>= 1).
        noise_dim: size of each z (>= 1).
        F: Algorithm 2's chunk length, in frames at the data's frame rate (20 fps: F = 40 is 2 s), >= 1;
            chunk k covers frames [k * F, min((k + 1) * F, T)).
        p_repeat: probability that a chunk reuses the previous chunk's z instead of drawing a fresh one.
        generator: optional torch.Generator for reproducible draws.
        device: where the result goes (sampling happens on the generator's device).
    """
    n_frames = check_integer(n_frames, "n_frames", where="noise.py")
    noise_dim = check_integer(noise_dim, "noise_dim", where="noise.py")
    F = check_integer(F, "F", where="noise.py")
    p_repeat = _check_probability("p_repeat", p_repeat)

    n_chunks = math.ceil(n_frames / F)
    sample_device = _sample_device(generator, device)
    # Every chunk draws a candidate and every boundary a coin, whatever the outcome, so the random stream
    # consumed depends only on (T, F, noise_dim).
    fresh = torch.randn(n_chunks, noise_dim, generator=generator, device=sample_device)
    coins = torch.rand(n_chunks - 1, generator=generator, device=sample_device)
    is_fresh = torch.cat([torch.ones(1, dtype=torch.bool, device=sample_device), coins >= p_repeat])
    # Chunk k uses the candidate of the latest fresh chunk at or before k.
    chunk_ids = torch.arange(n_chunks, device=sample_device)
    source = torch.cummax(torch.where(is_fresh, chunk_ids, torch.zeros_like(chunk_ids)), dim=0).values
    frames = fresh[source].repeat_interleave(F, dim=0)[:n_frames]
    return frames.to(device) if device is not None else frames


def _lengths_list(lengths: torch.Tensor | Sequence[int]) -> list[int]:
    if isinstance(lengths, torch.Tensor):
        if lengths.dim() != 1 or lengths.dtype.is_floating_point or lengths.dtype == torch.bool:
            raise ValueError(
                f"noise.py: lengths must be a 1-D integer tensor, got shape {tuple(lengths.shape)} "
                f"dtype {lengths.dtype}"
            )
        values = lengths.tolist()
    else:
        values = list(lengths)
    if not values:
        raise ValueError("noise.py: lengths is empty (need at least one sequence)")
    for i, n in enumerate(values):
        check_integer(n, f"lengths[{i}]", where="noise.py")
    return [int(n) for n in values]


def variating_noise_batch(
    lengths: torch.Tensor | Sequence[int],
    noise_dim: int,
    F: int = 40,
    p_repeat: float = 0.5,
    generator: torch.Generator | None = None,
    max_len: int | None = None,
) -> torch.Tensor:
    """Algorithm 2 noise for a padded batch: (B, T_max, noise_dim), zeros on padded frames.

    Each sequence gets its own chunk sequence (chunks of F frames, see `variating_noise`) starting at its
    frame 0. T_max is max(lengths) unless
    `max_len` is given (for batches padded beyond their longest sequence). The result is on the device of
    `lengths` when it is a tensor.
    """
    values = _lengths_list(lengths)
    noise_dim = check_integer(noise_dim, "noise_dim", where="noise.py")
    if max_len is None:
        max_len = max(values)
    elif check_integer(max_len, "max_len", where="noise.py") < max(values):
        raise ValueError(f"noise.py: max_len={max_len} is shorter than the longest length {max(values)}")
    device = lengths.device if isinstance(lengths, torch.Tensor) else None

    rows = []
    for n in values:
        z = variating_noise(n, noise_dim, F, p_repeat, generator=generator)
        rows.append(torch.cat([z, z.new_zeros(max_len - n, noise_dim)]))
    batch = torch.stack(rows)
    return batch.to(device) if device is not None else batch


def make_noise(
    kind: str,
    lengths: torch.Tensor | Sequence[int],
    noise_dim: int,
    F: int = 40,
    p_repeat: float = 0.5,
    generator: torch.Generator | None = None,
    max_len: int | None = None,
) -> torch.Tensor:
    """Noise of the given kind for a batch with these (B,) lengths.

    "repeat" -> (B, noise_dim); "variating" -> (B, T_max, noise_dim) (see `variating_noise_batch`).
    F (Algorithm 2's chunk length, frames at 20 fps) and p_repeat only matter for "variating".
    """
    if kind not in NOISE_KINDS:
        raise ValueError(f"noise.py: unknown noise kind {kind!r}; valid kinds are {', '.join(NOISE_KINDS)}")
    if kind == "repeat":
        values = _lengths_list(lengths)
        device = lengths.device if isinstance(lengths, torch.Tensor) else None
        return repeat_noise(len(values), noise_dim, generator=generator, device=device)
    return variating_noise_batch(lengths, noise_dim, F, p_repeat, generator=generator, max_len=max_len)
