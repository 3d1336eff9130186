"""The bidirectional LSTM engine of the generator and discriminator (`gesture_lit.models.networks`).

`MaskedBiLSTM` runs stacked bidirectional LSTM layers over a padded (B, T, in) batch of variable-length
sequences so that padding never reaches a real frame: the forward direction runs over the padded batch
(trailing padding comes after every real frame), the backward direction over each sequence reversed within
its own length (`reverse_within_length`). This computes what packed sequences compute, with the dense LSTM
kernels. To spend little time on padding, the batch is sorted by length and run in buckets of similar
length (`plan_buckets`), each trimmed to its longest sequence; the results do not depend on the bucketing.

Frame counts (`lengths_cpu`) are (B,) int64 tensors on the CPU, each in [1, T].
"""

import functools

import torch
from torch import nn


class _PermuteRows(torch.autograd.Function):
    """Rows of a 2-D tensor reordered by a permutation `index`, with `inverse` its inverse permutation.

    Autograd's own gradient for indexing scatter-adds into a zero tensor; the gradient of a permutation is
    the inverse permutation, another row gather, which is several times faster on a CPU.
    """

    @staticmethod
    def forward(ctx, x: torch.Tensor, index: torch.Tensor, inverse: torch.Tensor) -> torch.Tensor:
        ctx.save_for_backward(inverse)
        return x.index_select(0, index)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        (inverse,) = ctx.saved_tensors
        return grad.index_select(0, inverse), None, None


def permute_rows(x: torch.Tensor, index: torch.Tensor, inverse: torch.Tensor) -> torch.Tensor:
    """x[index] along dim 0 for a permutation `index` (of x.shape[0]) whose inverse is `inverse`."""
    rows = x.reshape(x.shape[0], -1)
    return _PermuteRows.apply(rows, index.to(x.device), inverse.to(x.device)).view(x.shape)


def _reversal_index(lengths_cpu: torch.Tensor, max_len: int) -> torch.Tensor:
    """Row index into a (B * max_len, F) view that reverses each sequence within its length."""
    steps = torch.arange(max_len).unsqueeze(0)
    lengths = lengths_cpu.unsqueeze(1)
    within = torch.where(steps < lengths, lengths - 1 - steps, steps)
    return (within + max_len * torch.arange(len(lengths_cpu)).unsqueeze(1)).reshape(-1)


def reverse_within_length(x: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Reverse each sequence of a padded (B, T, F) batch within its own length; padding stays at the end.

    `index` is `_reversal_index(lengths, T)`, computed once per batch by the caller. Applying the reversal
    twice gives the input back (the permutation is its own inverse, and its own gradient).
    """
    batch_size, max_len, features = x.shape
    frames = permute_rows(x.reshape(batch_size * max_len, features), index, index)
    return frames.view(batch_size, max_len, features)


@functools.lru_cache(maxsize=1024)
def plan_buckets(sorted_steps: tuple[int, ...], split_cost: int, unit: int = 8) -> tuple[int, ...]:
    """Sizes of consecutive buckets for sequences whose (rounded) lengths are `sorted_steps`, longest first.

    Buckets are made of whole units of `unit` sequences (the last unit may be smaller), so that bucket
    shapes repeat from batch to batch and the LSTM kernel's compiled primitives are reused. A bucket runs
    as many frames as its first (longest) sequence: its cost is counted as len(bucket) * that length
    sequence-frames, plus `split_cost` for the call itself. The cheapest grouping of units is found by
    dynamic programming: units of equal length share one bucket, and neighbouring units stay apart only
    when merging them would pad more than `split_cost` frames.
    """
    bounds = list(range(0, len(sorted_steps), unit)) + [len(sorted_steps)]
    n_units = len(bounds) - 1
    best = [0] * (n_units + 1)
    first_unit = [0] * (n_units + 1)
    for end in range(1, n_units + 1):
        costs = [
            best[start] + split_cost + sorted_steps[bounds[start]] * (bounds[end] - bounds[start])
            for start in range(end)
        ]
        first_unit[end] = min(range(end), key=costs.__getitem__)
        best[end] = costs[first_unit[end]]
    sizes = []
    end = n_units
    while end > 0:
        start = first_unit[end]
        sizes.append(bounds[end] - bounds[start])
        end = start
    return tuple(reversed(sizes))


def _run_lstm(lstm: nn.LSTM, x: torch.Tensor) -> torch.Tensor:
    """Output (B, T, hidden) of a one-layer, batch-first `lstm` from a zero state.

    Calls the LSTM kernel directly so that, when no gradient is recorded, it runs in inference mode
    (oneDNN then keeps no workspace for a backward pass: about 10% faster). One layer without dropout
    computes the same in either mode.
    """
    lstm._update_flat_weights()  # as nn.LSTM.forward does: follows parameters swapped in (functional_call)
    zeros = x.new_zeros(1, x.shape[0], lstm.hidden_size)
    output, _, _ = torch.lstm(
        x, (zeros, zeros), lstm._flat_weights, lstm.bias, 1, 0.0, torch.is_grad_enabled(), False, True
    )
    return output


def _fit_length(x: torch.Tensor, frames: int) -> torch.Tensor:
    """A (B, T', F) batch cut or zero-padded along time to (B, frames, F)."""
    x = x[:, :frames]
    return nn.functional.pad(x, (0, 0, 0, frames - x.shape[1]))


class MaskedBiLSTM(nn.Module):
    """Bidirectional LSTM over a padded (B, T, in) batch in which padding never reaches a real frame.

    Each layer runs a forward LSTM over the padded batch (trailing padding comes after every real frame, so
    it cannot influence them) and a backward LSTM over each sequence reversed within its length (padding
    again at the end). This is exactly what packed sequences compute, but runs the dense LSTM kernels,
    5 to 8 times faster on a CPU than packed input (measured here for batch 32, 240 frames).

    Args:
        split_cost: sequences are sorted by length and run in buckets of whole units of `bucket_unit`
            sequences (`plan_buckets`), each over its longest length only; this is the cost of one more
            bucket, in sequence-frames (650 is one call at the paper's sizes here). 0 keeps every unit
            apart; a huge value runs the batch as one bucket.
        bucket_unit: buckets hold whole units of this many sequences, so that their shapes repeat.
        length_quantum: each bucket runs over its longest length rounded up to a multiple of this many
            frames. The CPU kernel (oneDNN) compiles a primitive for every new input shape, which costs as
            much as a short call; rounding lets the shapes repeat, at a few frames of padding per bucket.
    """

    def __init__(
        self,
        input_size: int,
        hidden_size: int,
        num_layers: int,
        dropout: float,
        split_cost: int = 650,
        bucket_unit: int = 8,
        length_quantum: int = 16,
    ):
        super().__init__()
        self.split_cost = split_cost
        self.bucket_unit = bucket_unit
        self.length_quantum = length_quantum
        self.forward_layers = nn.ModuleList()
        self.backward_layers = nn.ModuleList()
        for layer in range(num_layers):
            size = input_size if layer == 0 else 2 * hidden_size
            self.forward_layers.append(nn.LSTM(size, hidden_size, batch_first=True))
            self.backward_layers.append(nn.LSTM(size, hidden_size, batch_first=True))
        self.dropout = nn.Dropout(dropout)

    def _rounded(self, frames: torch.Tensor) -> torch.Tensor:
        """Frame counts rounded up to a multiple of `length_quantum`."""
        quantum = self.length_quantum or 1
        return (frames + quantum - 1) // quantum * quantum

    def forward(self, x: torch.Tensor, lengths_cpu: torch.Tensor) -> torch.Tensor:
        """(B, T, in), CPU lengths (B,) -> (B, T, 2 * hidden_size); values at padded frames are arbitrary.

        The batch runs in buckets of similar length (sorted by length, each trimmed to its longest
        sequence), so little time goes into padding; results do not depend on the bucketing.
        """
        max_len = x.shape[1]
        order = torch.argsort(lengths_cpu, descending=True, stable=True)
        ordered_lengths = lengths_cpu[order]
        steps = self._rounded(ordered_lengths)
        if int(steps[0]) > max_len:  # rounding reaches past the batch's padding
            x = nn.functional.pad(x, (0, 0, 0, int(steps[0]) - max_len))
        sizes = plan_buckets(tuple(steps.tolist()), self.split_cost, self.bucket_unit)
        if len(sizes) == 1:  # one bucket: no reordering needed
            return _fit_length(self._run(x[:, : int(steps[0])], lengths_cpu), max_len)

        inverse = torch.argsort(order)
        buckets = permute_rows(x, order, inverse).split(sizes)
        # split, not slices of the whole batch: a slice's gradient is a zero tensor of the whole batch
        pieces = [
            _fit_length(self._run(bucket[:, : int(bucket_steps[0])], lengths), max_len)
            for bucket, lengths, bucket_steps in zip(
                buckets, ordered_lengths.split(sizes), steps.split(sizes)
            )
        ]
        return permute_rows(torch.cat(pieces), inverse, order)

    def _run(self, x: torch.Tensor, lengths_cpu: torch.Tensor) -> torch.Tensor:
        reversal = _reversal_index(lengths_cpu, x.shape[1]).to(x.device)
        for layer, (forward_lstm, backward_lstm) in enumerate(zip(self.forward_layers, self.backward_layers)):
            if layer > 0:
                x = self.dropout(x)
            ahead = _run_lstm(forward_lstm, x)
            behind = _run_lstm(backward_lstm, reverse_within_length(x, reversal))
            x = torch.cat([ahead, reverse_within_length(behind, reversal)], dim=-1)
        return x
