"""Generator and discriminator of the conditional GAN (Wu et al., Electronics 2021).

Both networks work frame by frame on variable-length batches at 20 fps:

    Generator:      speech (B, T, 6) + noise z  ->  upper-body pose (B, T, 33)
    Discriminator:  pose (B, T, 33) + speech (B, T, 6)  ->  one real/fake logit per frame (B, T)

Each input stream goes through its own linear layer + leaky ReLU to `embed_dim`, the embeddings are
concatenated and read by a bidirectional LSTM whose backward direction reads each sequence reversed within
its own length (`_MaskedBiLSTM`), so it starts at the sequence's last real frame and never reads padding: a
sequence gives the same output alone as inside a padded batch. Outputs at padded frames are zeroed.

Pure torch modules; training logic (losses, unrolling) lives elsewhere.
"""

import functools
import math

import torch
import torch.nn.functional as F
from torch import nn

from gesture_lit.skeleton import topological_order

LEAKY_SLOPE = 0.01


def length_mask(lengths: torch.Tensor, max_len: int) -> torch.Tensor:
    """(B,) frame counts -> (B, max_len) bool mask, True on real frames, False on padding."""
    if lengths.dim() != 1:
        raise ValueError(f"networks.py: lengths must have shape (B,), got {tuple(lengths.shape)}")
    frames = torch.arange(max_len, device=lengths.device)
    return frames.unsqueeze(0) < lengths.unsqueeze(1)


def masked_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of `values` (B, T, ...) over the real frames given by `mask` (B, T) and all trailing dims.

    Padded entries are excluded even if they hold NaN or inf. Returns a 0-dim tensor; an all-False mask
    gives 0 rather than NaN (the denominator is clamped to 1).
    """
    if mask.shape != values.shape[:2]:
        raise ValueError(
            f"networks.py: mask shape {tuple(mask.shape)} does not match the first two dims of values "
            f"{tuple(values.shape)}"
        )
    mask = mask.to(torch.bool).reshape(mask.shape + (1,) * (values.dim() - 2)).expand_as(values)
    total = torch.where(mask, values, torch.zeros((), dtype=values.dtype, device=values.device)).sum()
    return total / mask.sum().clamp(min=1).to(values.dtype)


def check_lengths(
    lengths: torch.Tensor, batch_size: int, max_len: int, where: str = "networks.py"
) -> torch.Tensor:
    """Validate (B,) integer lengths in [1, max_len]; return them as a CPU int64 tensor. Errors start with
    `where` (the module that checked)."""
    if lengths.dim() != 1 or lengths.shape[0] != batch_size:
        raise ValueError(f"{where}: lengths must have shape ({batch_size},), got {tuple(lengths.shape)}")
    if lengths.dtype.is_floating_point or lengths.dtype == torch.bool:
        raise ValueError(f"{where}: lengths must be an integer tensor, got dtype {lengths.dtype}")
    lengths_cpu = lengths.detach().to("cpu", torch.int64)
    if batch_size > 0 and (lengths_cpu.min() < 1 or lengths_cpu.max() > max_len):
        raise ValueError(
            f"{where}: every length must be in [1, {max_len}] (the padded T), got {lengths_cpu.tolist()}"
        )
    return lengths_cpu


def check_frames(name: str, x: torch.Tensor, feature_dim: int, where: str = "networks.py") -> None:
    """Validate a (B, T, feature_dim) batch of per-frame features."""
    if x.dim() != 3 or x.shape[-1] != feature_dim:
        raise ValueError(f"{where}: {name} must have shape (B, T, {feature_dim}), got {tuple(x.shape)}")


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


class _MaskedBiLSTM(nn.Module):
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


class SkeletonPose(nn.Module):
    """Per-frame features -> poses that keep the skeleton (the generator's `skeleton` output layer).

    A linear layer gives, per frame, each root joint's position and each link's length within the training
    data's range, min + (max - min) * sigmoid(output) (a rigid bone's range is a point: its length is kept
    exactly), and each link's direction: the training mean direction plus the layer's output, normalised.
    (A box on the directions' coordinates was tried: the rest pose, arms hanging straight down, lies on its
    edge, where the sigmoid saturates, and the generator never reached it.)
    Positions follow by forward kinematics down the links (world-frame offsets), in file units, and are then
    scaled as the data is (`scale_centre`, `scale_half`: the motion scaler).

    Args (file units, plain lists as `gesture_lit.skeleton.skeleton_statistics` gives them):
        in_dim: features per frame.
        parents: (J,) nearest generated ancestor of each joint, -1 for a root.
        root_min, root_max: (n_roots, 3); link_min, link_max: (n_links,);
        mean_direction: (n_links, 3).
        scale_centre, scale_half: (3J,) the motion scaler: scaled = (x - centre) / half.
    """

    def __init__(
        self,
        in_dim: int,
        parents: list[int],
        root_min: list,
        root_max: list,
        link_min: list,
        link_max: list,
        mean_direction: list,
        scale_centre: list,
        scale_half: list,
    ):
        super().__init__()
        self.parents = [int(p) for p in parents]
        self.roots = [j for j, p in enumerate(self.parents) if p < 0]
        self.link_children = [j for j, p in enumerate(self.parents) if p >= 0]
        n_roots, n_links, n_values = len(self.roots), len(self.link_children), 3 * len(self.parents)
        if not n_roots:
            raise ValueError("networks.py: a skeleton needs at least one root joint (parent -1)")
        # Forward kinematics in an order where parents come first: (joint, is a root, its root or link index).
        where = {j: (True, k) for k, j in enumerate(self.roots)} | {
            j: (False, k) for k, j in enumerate(self.link_children)
        }
        self.steps = [(j, *where[j]) for j in topological_order(self.parents)]
        for name, value, shape in (
            ("root_min", root_min, (n_roots, 3)),
            ("root_max", root_max, (n_roots, 3)),
            ("link_min", link_min, (n_links,)),
            ("link_max", link_max, (n_links,)),
            ("mean_direction", mean_direction, (n_links, 3)),
            ("scale_centre", scale_centre, (n_values,)),
            ("scale_half", scale_half, (n_values,)),
        ):
            tensor = torch.as_tensor(value, dtype=torch.float32).reshape(-1)
            if tensor.numel() != math.prod(shape):
                raise ValueError(
                    f"networks.py: skeleton {name} must have shape {shape}, got {len(tensor)} values"
                )
            self.register_buffer(name, tensor.reshape(shape), persistent=False)
        self.linear = nn.Linear(in_dim, 3 * n_roots + 4 * n_links)
        with torch.no_grad():  # start near the mean pose: small outputs around the mean directions
            self.linear.weight.mul_(0.1)
            self.linear.bias.zero_()

    @property
    def pose_dim(self) -> int:
        return 3 * len(self.parents)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        """h (B, T, in_dim) -> scaled poses (B, T, 3J)."""
        raw = self.linear(h)
        n_roots, n_links = len(self.roots), len(self.link_children)
        raw_root, raw_direction, raw_length = raw.split([3 * n_roots, 3 * n_links, n_links], dim=-1)
        root = self.root_min + (self.root_max - self.root_min) * torch.sigmoid(
            raw_root.unflatten(-1, (n_roots, 3))
        )
        direction = F.normalize(self.mean_direction + raw_direction.unflatten(-1, (n_links, 3)), dim=-1)
        length = self.link_min + (self.link_max - self.link_min) * torch.sigmoid(raw_length)
        offset = direction * length.unsqueeze(-1)
        positions: list[torch.Tensor | None] = [None] * len(self.parents)
        for j, is_root, k in self.steps:
            positions[j] = root[..., k, :] if is_root else positions[self.parents[j]] + offset[..., k, :]
        pose = torch.stack(positions, dim=-2).flatten(-2)
        return (pose - self.scale_centre) / self.scale_half


class Generator(nn.Module):
    """Speech + noise -> pose sequence.

    speech (B, T, speech_dim) and noise z each -> Linear -> leaky ReLU (embed_dim); concatenated
    (2 * embed_dim) -> bidirectional LSTM (hidden_size, num_layers) -> leaky ReLU -> per-frame Linear
    -> pose (B, T, pose_dim). With `skeleton` (see `SkeletonPose`) the last layer keeps the skeleton instead:
    link directions and lengths, positions by forward kinematics.
    """

    def __init__(
        self,
        speech_dim: int = 6,
        noise_dim: int = 10,
        pose_dim: int = 33,
        embed_dim: int = 64,
        hidden_size: int = 128,
        num_layers: int = 2,
        dropout: float = 0.0,
        skeleton: dict | None = None,
    ):
        super().__init__()
        self.speech_dim = speech_dim
        self.noise_dim = noise_dim
        self.pose_dim = pose_dim
        self.speech_embed = nn.Linear(speech_dim, embed_dim)
        self.noise_embed = nn.Linear(noise_dim, embed_dim)
        self.bilstm = _MaskedBiLSTM(2 * embed_dim, hidden_size, num_layers, dropout)
        if skeleton is None:
            self.to_pose = nn.Linear(2 * hidden_size, pose_dim)
        else:
            self.to_pose = SkeletonPose(2 * hidden_size, **skeleton)
            if self.to_pose.pose_dim != pose_dim:
                raise ValueError(
                    f"networks.py: the skeleton has {self.to_pose.pose_dim} pose values, pose_dim is {pose_dim}"
                )

    def forward(self, speech: torch.Tensor, noise: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Generate poses.

        Args:
            speech: (B, T, speech_dim) prosodic features, padded past each sequence's length.
            noise: (B, noise_dim), one z per sequence repeated over all frames, or (B, T, noise_dim), a
                per-frame noise sequence (e.g. the chunked "variating" noise of Algorithm 2).
            lengths: (B,) integer number of real frames of each sequence, 1 <= length <= T.
        Returns:
            (B, T, pose_dim) poses, zero at padded frames.
        """
        check_frames("speech", speech, self.speech_dim)
        batch_size, max_len, _ = speech.shape
        lengths_cpu = check_lengths(lengths, batch_size, max_len)

        if noise.dim() == 2 and noise.shape == (batch_size, self.noise_dim):
            z = F.leaky_relu(self.noise_embed(noise), LEAKY_SLOPE)
            z = z.unsqueeze(1).expand(batch_size, max_len, z.shape[-1])
        elif noise.dim() == 3 and noise.shape == (batch_size, max_len, self.noise_dim):
            z = F.leaky_relu(self.noise_embed(noise), LEAKY_SLOPE)
        else:
            raise ValueError(
                f"networks.py: noise must have shape ({batch_size}, {self.noise_dim}) or "
                f"({batch_size}, {max_len}, {self.noise_dim}), got {tuple(noise.shape)}"
            )
        s = F.leaky_relu(self.speech_embed(speech), LEAKY_SLOPE)

        h = self.bilstm(torch.cat([s, z], dim=-1), lengths_cpu)
        pose = self.to_pose(F.leaky_relu(h, LEAKY_SLOPE))
        mask = length_mask(lengths_cpu.to(pose.device), max_len)
        return pose * mask.unsqueeze(-1).to(pose.dtype)


class Discriminator(nn.Module):
    """(pose, speech) -> per-frame real/fake logit.

    pose (B, T, pose_dim) and speech (B, T, speech_dim) each -> Linear -> leaky ReLU (embed_dim); concatenated
    -> bidirectional LSTM (hidden_size, num_layers) -> per-frame Linear -> logits (B, T).
    """

    def __init__(
        self,
        pose_dim: int = 33,
        speech_dim: int = 6,
        embed_dim: int = 64,
        hidden_size: int = 128,
        num_layers: int = 2,
        dropout: float = 0.0,
        pose_statistics: dict | None = None,
    ):
        super().__init__()
        self.pose_dim = pose_dim
        self.speech_dim = speech_dim
        # Standardise each pose dimension before scoring (mean 0, std 1 over the training poses), so a joint that
        # moves little (the head's sway under a shared scale) is as visible to D as the wrists.
        self.standardize = pose_statistics is not None
        if self.standardize:
            mean = torch.as_tensor(pose_statistics["mean"], dtype=torch.float32)
            std = torch.as_tensor(pose_statistics["std"], dtype=torch.float32)
            if mean.shape != (pose_dim,) or std.shape != (pose_dim,):
                raise ValueError(
                    f"networks.py: pose_statistics need {pose_dim} values each, got {tuple(mean.shape)}, {tuple(std.shape)}"
                )
            self.register_buffer("pose_mean", mean)
            self.register_buffer("pose_std", std.clamp(min=1e-6))
        self.pose_embed = nn.Linear(pose_dim, embed_dim)
        self.speech_embed = nn.Linear(speech_dim, embed_dim)
        self.bilstm = _MaskedBiLSTM(2 * embed_dim, hidden_size, num_layers, dropout)
        self.to_logit = nn.Linear(2 * hidden_size, 1)

    def forward(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Score poses given speech.

        Args:
            pose: (B, T, pose_dim) real or generated poses.
            speech: (B, T, speech_dim) the conditioning speech features.
            lengths: (B,) integer number of real frames of each sequence, 1 <= length <= T.
        Returns:
            (B, T) unnormalised logits (real = high), zero at padded frames.
        """
        check_frames("pose", pose, self.pose_dim)
        check_frames("speech", speech, self.speech_dim)
        if pose.shape[:2] != speech.shape[:2]:
            raise ValueError(
                f"networks.py: pose {tuple(pose.shape)} and speech {tuple(speech.shape)} differ in (B, T)"
            )
        batch_size, max_len, _ = pose.shape
        lengths_cpu = check_lengths(lengths, batch_size, max_len)

        if self.standardize:
            pose = (pose - self.pose_mean) / self.pose_std
        p = F.leaky_relu(self.pose_embed(pose), LEAKY_SLOPE)
        s = F.leaky_relu(self.speech_embed(speech), LEAKY_SLOPE)
        h = self.bilstm(torch.cat([p, s], dim=-1), lengths_cpu)
        logits = self.to_logit(h).squeeze(-1)
        mask = length_mask(lengths_cpu.to(logits.device), max_len)
        return logits * mask.to(logits.dtype)
