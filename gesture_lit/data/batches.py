"""The batch layout that data and models share: padded batches of whole utterances, and their length masks.

One utterance is a dict of float32 arrays over its T frames at 20 fps (`ARRAY_KEYS`): "speech" (T, 6),
"mfcc" (T, n_mfcc), "motion" (T, D), plus its "name". A batch (`pad_collate`) is a dict: the same keys as
(B, T, ...) float32 tensors, zero after each sequence's length, T the batch's longest; "lengths" (B,) int64;
"names" list of B str. A model that needs several independent batches per iteration receives them
concatenated in one batch and cuts them apart with `split_batch`. `length_mask` and `masked_mean` keep
padding out of every loss and statistic.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

ARRAY_KEYS = ("speech", "mfcc", "motion")


def pad_collate(items: Sequence[dict]) -> dict:
    """Pad sequences with zeros to the longest in the batch; see the module docstring for the layout."""
    lengths = torch.tensor([len(item["motion"]) for item in items], dtype=torch.long)
    batch = {
        key: torch.nn.utils.rnn.pad_sequence([item[key] for item in items], batch_first=True)
        for key in ARRAY_KEYS
    }
    batch["lengths"] = lengths
    batch["names"] = [item["name"] for item in items]
    return batch


def split_batch(batch: dict, parts: int) -> list[dict]:
    """Cut a concatenated batch (see `gesture_lit.data.datamodule.RandomBatchSampler`) into `parts` equal
    batches, each trimmed to its own longest sequence."""
    size = len(batch["lengths"])
    if size % parts:
        raise ValueError(f"a batch of {size} sequences cannot be split into {parts} equal parts")
    step = size // parts
    pieces = []
    for start in range(0, size, step):
        lengths = batch["lengths"][start : start + step]
        longest = int(lengths.max())
        piece = {key: batch[key][start : start + step, :longest] for key in ARRAY_KEYS}
        piece["lengths"] = lengths
        piece["names"] = batch["names"][start : start + step]
        pieces.append(piece)
    return pieces


def length_mask(lengths: torch.Tensor, max_len: int) -> torch.Tensor:
    """(B,) frame counts -> (B, max_len) bool mask, True on real frames, False on padding."""
    if lengths.dim() != 1:
        raise ValueError(f"batches.py: lengths must have shape (B,), got {tuple(lengths.shape)}")
    frames = torch.arange(max_len, device=lengths.device)
    return frames.unsqueeze(0) < lengths.unsqueeze(1)


def masked_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of `values` (B, T, ...) over the real frames given by `mask` (B, T) and all trailing dims.

    Padded entries are excluded even if they hold NaN or inf. Returns a 0-dim tensor; an all-False mask
    gives 0 rather than NaN (the denominator is clamped to 1).
    """
    if mask.shape != values.shape[:2]:
        raise ValueError(
            f"batches.py: mask shape {tuple(mask.shape)} does not match the first two dims of values "
            f"{tuple(values.shape)}"
        )
    mask = mask.to(torch.bool).reshape(mask.shape + (1,) * (values.dim() - 2)).expand_as(values)
    total = torch.where(mask, values, torch.zeros((), dtype=values.dtype, device=values.device)).sum()
    return total / mask.sum().clamp(min=1).to(values.dtype)
