"""Kernel-density log-likelihood of real gesture frames under generated ones (the paper's metric).

Protocol (paper and its official code): generate one motion per test utterance, pool every generated frame
(N, 33) in original units, pick a Gaussian-kernel bandwidth from ``np.logspace(-1, 1, 20)`` by 3-fold
cross-validation on the generated frames, fit the KDE on all generated frames and report the mean log density
of the real test frames with SE = std(per-frame log density) / sqrt(number of test sequences). Repeat for
several generation seeds and average (`average_scores`). The "Ground Truth" row is
``kde_log_likelihood(real, real, n_sequences)``: bandwidth chosen on, fitted on and scoring the real frames.

This follows scikit-learn's ``GridSearchCV(KernelDensity(), {"bandwidth": ...}, cv=3)`` followed by
``score_samples`` (same folds, same normalisation, same tie-breaking), but computes every kernel sum exactly,
by brute force in torch: squared distances by matrix products, chunked over query rows, then a log-sum-exp.
The cross-validation computes each fold's held-out-vs-train distance block once and derives all bandwidths
from it. Where scikit-learn's tree algorithm is accurate the two agree to ~1e-10; where kernel values span
many orders of magnitude (bandwidth small against the spread of the data, common in 33 dimensions) its
log-space bound bookkeeping loses mass (scikit-learn issues #7492, #27186) and its log densities are off by
up to tens of nats per frame, while these stay exact.

Gaussian KDE log density on train rows x_1..x_N in D dimensions with bandwidth h:
    log p(y) = logsumexp_i(-|y - x_i|^2 / (2 h^2)) - log N - (D / 2) log(2 pi h^2)
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from gesture_lit.infra.checks import check_integer

DEFAULT_BANDWIDTHS = np.logspace(-1, 1, 20)
DEFAULT_BANDWIDTHS.setflags(write=False)

# Distance block per chunk of query rows. On CPU a block that stays in L2 cache together with its scratch copy
# is ~1.8x faster than a large one (each bandwidth makes four passes over it); on GPU a large block keeps
# kernel launches few.
CPU_BLOCK_BYTES = 2**20
GPU_BLOCK_BYTES = 64 * 2**20

# Kernel exponents are clamped at -EXP_FLOOR before exp(): exp(-700) ~ 1e-304 is far below float64 precision
# next to the nearest neighbour's term (exactly 1 after shifting), so the result is unchanged, while exp() of
# arguments that underflow to subnormals or zero runs 10-100x slower on CPU.
EXP_FLOOR = 700.0


@dataclass
class KdeScore:
    """KDE log-likelihood of the real frames of one evaluation run (one generation seed)."""

    mean: float  # mean log density of the real frames
    se: float  # std(per_frame) / sqrt(n_sequences)
    bandwidth: float  # bandwidth chosen by cross-validation on the fitted frames
    per_frame: np.ndarray  # (M,) log density of each real frame


def _check_frames(frames, name: str) -> np.ndarray:
    """(N, D) finite float64 array, or a ValueError naming `name`."""
    array = np.asarray(frames, dtype=np.float64)
    if array.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D array (frames, features), got shape {array.shape}")
    if array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(f"{name}: expected at least one frame and one feature, got shape {array.shape}")
    if not np.isfinite(array).all():
        bad_frame = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
        raise ValueError(f"{name}: non-finite value (NaN or inf) in frame {bad_frame}")
    return array


def _check_bandwidths(bandwidths) -> np.ndarray:
    array = np.asarray(bandwidths, dtype=np.float64)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"bandwidths: expected a non-empty 1-D sequence, got shape {array.shape}")
    if not (np.isfinite(array).all() and (array > 0).all()):
        raise ValueError(f"bandwidths: every bandwidth must be positive and finite, got {array.tolist()}")
    return array


def _rows_per_chunk(n_train: int, device: torch.device, dtype: torch.dtype, chunk_size) -> int:
    if chunk_size is not None:
        return check_integer(chunk_size, "chunk_size")
    budget = GPU_BLOCK_BYTES if device.type == "cuda" else CPU_BLOCK_BYTES
    itemsize = torch.empty((), dtype=dtype).element_size()
    return max(1, budget // (n_train * itemsize))


def _log_kernel_sums(
    train: torch.Tensor, query: torch.Tensor, bandwidths: np.ndarray, rows: int
) -> torch.Tensor:
    """logsumexp_i(-|y - x_i|^2 / (2 h^2)) for every query row y and bandwidth h.

    train (N, D) and query (M, D) on one device and dtype; bandwidths (B,); rows = query rows per chunk.
    Returns (B, M). Each chunk's squared distances are computed once and shared by all bandwidths.
    """
    scales = [1.0 / (2.0 * h * h) for h in bandwidths.tolist()]
    sums = torch.empty(len(scales), query.shape[0], dtype=train.dtype, device=train.device)
    train_sq_norms = train.square().sum(1)
    for start in range(0, query.shape[0], rows):
        block = query[start : start + rows]
        # |y - x|^2 = |y|^2 + |x|^2 - 2 y.x; rounding can make it slightly negative, hence the clamp.
        sq_dist = torch.addmm(train_sq_norms, block, train.T, alpha=-2.0)
        sq_dist.add_(block.square().sum(1, keepdim=True)).clamp_(min=0.0)
        # Shift each row by its nearest neighbour so the largest term is exp(0) = 1: no overflow/underflow.
        nearest = sq_dist.amin(1, keepdim=True)
        sq_dist.sub_(nearest)
        farthest = float(sq_dist.max())
        exponent = torch.empty_like(sq_dist)
        for b, scale in enumerate(scales):
            torch.mul(sq_dist, -scale, out=exponent)
            if farthest * scale > EXP_FLOOR:
                exponent.clamp_(min=-EXP_FLOOR)
            sums[b, start : start + rows] = exponent.exp_().sum(1).log_() - scale * nearest[:, 0]
    return sums


def _log_normaliser(n_train: int, dim: int, bandwidths: np.ndarray) -> np.ndarray:
    """(B,) log N + (D / 2) log(2 pi h^2): what a Gaussian KDE subtracts from the log-sum-exp."""
    return math.log(n_train) + 0.5 * dim * np.log(2.0 * np.pi * bandwidths**2)


def _to_tensor(array: np.ndarray, device, dtype: torch.dtype) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(array)).to(device=device, dtype=dtype)


def kde_log_density(
    train: np.ndarray,
    query: np.ndarray,
    bandwidth: float,
    device=None,
    chunk_size=None,
    *,
    dtype: torch.dtype = torch.float64,
) -> np.ndarray:
    """(M,) log density of each query row under a Gaussian KDE on `train` (N, D) with `bandwidth`.

    Same as scikit-learn's ``KernelDensity(bandwidth=bandwidth).fit(train).score_samples(query)`` where that is
    accurate (see the module docstring), exact otherwise. device: torch device (default CPU); chunk_size: query
    rows per distance block (default: a 1 MB block on CPU, 64 MB on GPU); dtype: compute precision (results are
    returned as float64 numpy).
    """
    train = _check_frames(train, "train")
    query = _check_frames(query, "query")
    if query.shape[1] != train.shape[1]:
        raise ValueError(f"query has {query.shape[1]} features per frame but train has {train.shape[1]}")
    bandwidths = _check_bandwidths([bandwidth])
    device = torch.device("cpu" if device is None else device)
    # Distances are shift-invariant; centring keeps |y|^2 + |x|^2 - 2 y.x from cancelling catastrophically.
    centre = train.mean(axis=0)
    train_t = _to_tensor(train - centre, device, dtype)
    query_t = _to_tensor(query - centre, device, dtype)
    rows = _rows_per_chunk(train.shape[0], device, dtype, chunk_size)
    sums = _log_kernel_sums(train_t, query_t, bandwidths, rows)[0]
    return sums.cpu().double().numpy() - _log_normaliser(train.shape[0], train.shape[1], bandwidths)[0]


def select_bandwidth(
    samples: np.ndarray,
    bandwidths=DEFAULT_BANDWIDTHS,
    n_folds: int = 3,
    device=None,
    *,
    dtype: torch.dtype = torch.float64,
) -> tuple[float, np.ndarray]:
    """Bandwidth maximising the cross-validated held-out log-likelihood of `samples` (N, D).

    Same as ``GridSearchCV(KernelDensity(), {"bandwidth": bandwidths}, cv=n_folds)``: contiguous unshuffled
    folds (the first N % n_folds folds one sample larger), each fold scored by the total log density of its
    held-out samples under a KDE on the other folds, scores averaged over folds, ties to the first bandwidth.
    Returns (chosen bandwidth, (B,) mean held-out total log-likelihood per bandwidth).
    """
    samples = _check_frames(samples, "samples")
    bandwidths = _check_bandwidths(bandwidths)
    n_folds = check_integer(n_folds, "n_folds", minimum=2)
    n, dim = samples.shape
    if n < n_folds:
        raise ValueError(f"samples: {n} frames cannot be split into n_folds={n_folds} cross-validation folds")
    device = torch.device("cpu" if device is None else device)
    frames = _to_tensor(samples - samples.mean(axis=0), device, dtype)

    fold_sizes = np.full(n_folds, n // n_folds)
    fold_sizes[: n % n_folds] += 1
    fold_scores = np.empty((n_folds, bandwidths.size))
    stop = 0
    for fold, size in enumerate(fold_sizes.tolist()):
        start, stop = stop, stop + size
        held_out = frames[start:stop]
        train = torch.cat([frames[:start], frames[stop:]])
        rows = _rows_per_chunk(n - size, device, dtype, None)
        held_out_sums = _log_kernel_sums(train, held_out, bandwidths, rows).sum(1).cpu().double().numpy()
        fold_scores[fold] = held_out_sums - size * _log_normaliser(n - size, dim, bandwidths)
    mean_scores = fold_scores.mean(axis=0)
    return float(bandwidths[int(np.argmax(mean_scores))]), mean_scores


def kde_log_likelihood(
    generated: np.ndarray,
    real: np.ndarray,
    n_sequences: int,
    bandwidths=DEFAULT_BANDWIDTHS,
    n_folds=3,
    device=None,
    *,
    dtype: torch.dtype = torch.float64,
) -> KdeScore:
    """Mean log density of the real frames under a KDE on the generated frames (one evaluation run).

    generated (N, D): pooled generated frames; real (M, D): pooled real test frames, same units;
    n_sequences: number of test sequences (the SE divides the per-frame std by its square root).
    The bandwidth is chosen by `select_bandwidth` on the generated frames; the KDE is then fitted on all of them.
    """
    generated = _check_frames(generated, "generated")
    real = _check_frames(real, "real")
    if real.shape[1] != generated.shape[1]:
        raise ValueError(
            f"real has {real.shape[1]} features per frame but generated has {generated.shape[1]}"
        )
    n_sequences = check_integer(n_sequences, "n_sequences")
    bandwidth, _ = select_bandwidth(generated, bandwidths, n_folds, device, dtype=dtype)
    per_frame = kde_log_density(generated, real, bandwidth, device, dtype=dtype)
    return KdeScore(
        mean=float(per_frame.mean()),
        se=float(per_frame.std() / math.sqrt(n_sequences)),
        bandwidth=bandwidth,
        per_frame=per_frame,
    )


def average_scores(scores: Sequence[KdeScore]) -> dict:
    """Average of several runs (generation seeds): {"mean", "se", "n_seeds", "bandwidths"}."""
    if len(scores) == 0:
        raise ValueError("average_scores: expected at least one KdeScore, got none")
    return {
        "mean": float(np.mean([score.mean for score in scores])),
        "se": float(np.mean([score.se for score in scores])),
        "n_seeds": len(scores),
        "bandwidths": [float(score.bandwidth) for score in scores],
    }
