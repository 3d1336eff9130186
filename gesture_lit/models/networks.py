"""Generator and discriminator of the conditional GAN (Wu et al., Electronics 2021).

Both networks work frame by frame on variable-length batches at 20 fps:

    Generator:      speech (B, T, 6) + noise z  ->  upper-body pose (B, T, 33)
    Discriminator:  pose (B, T, 33) + speech (B, T, 6)  ->  one real/fake logit per frame (B, T)
    WindowedDiscriminator (not in the paper): the same, plus logits per window of w frames (B, ceil(T / w))

Each input stream goes through its own linear layer + leaky ReLU to `embed_dim`, the embeddings are
concatenated and read by a bidirectional LSTM whose backward direction reads each sequence reversed within
its own length (`gesture_lit.models.lstm.MaskedBiLSTM`, the engine that runs it fast on padded batches), so
it starts at the sequence's last real frame and never reads padding: a sequence gives the same output alone
as inside a padded batch. Outputs at padded frames are zeroed.

Pure torch modules; training logic (losses, unrolling) lives elsewhere.
"""

import math

import torch
import torch.nn.functional as F
from torch import nn

from gesture_lit.data.batches import length_mask
from gesture_lit.data.skeleton import topological_order
from gesture_lit.models.lstm import MaskedBiLSTM

LEAKY_SLOPE = 0.01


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


class SkeletonPose(nn.Module):
    """Per-frame features -> poses that keep the skeleton (the generator's `skeleton` output layer).

    A linear layer gives, per frame, each root joint's position and each link's length within the training
    data's range, min + (max - min) * sigmoid(output) (a rigid bone's range is a point: its length is kept
    exactly), and each link's direction: the training mean direction plus the layer's output, normalised.
    (A box on the directions' coordinates was tried: the rest pose, arms hanging straight down, lies on its
    edge, where the sigmoid saturates, and the generator never reached it.)
    Positions follow by forward kinematics down the links (world-frame offsets), in file units, and are then
    scaled as the data is (`scale_centre`, `scale_half`: the motion scaler).

    Args (file units, plain lists as `gesture_lit.data.skeleton.skeleton_statistics` gives them):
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


def speech_embedding(speech_dim: int, embed_dim: int, context_frames: int = 1) -> nn.Module:
    """The speech stream's first layer: a per-frame Linear (context_frames = 1, the paper) or a temporal
    convolution that reads each frame with the (context_frames - 1) / 2 frames either side (odd, zero past the
    ends; the networks zero the padded frames first (`context_speech`), so a sequence gets the same embedding
    alone as in a padded batch)."""
    if context_frames == 1:
        return nn.Linear(speech_dim, embed_dim)
    if context_frames < 1 or context_frames % 2 == 0:
        raise ValueError(f"networks.py: speech_context_frames must be odd and >= 1, got {context_frames}")
    return SpeechContext(speech_dim, embed_dim, context_frames)


def context_speech(embedding: nn.Module, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """`speech` as the embedding should read it: unchanged for the per-frame Linear, padded frames zeroed for a
    `SpeechContext`, whose real frames near a sequence's end would otherwise read the padding."""
    if not isinstance(embedding, SpeechContext):
        return speech
    return speech * length_mask(lengths.to(speech.device), speech.shape[1]).unsqueeze(-1).to(speech.dtype)


class SpeechContext(nn.Module):
    """(B, T, speech_dim) -> (B, T, embed_dim): a Conv1d over time, kernel `context_frames`, centred."""

    def __init__(self, speech_dim: int, embed_dim: int, context_frames: int):
        super().__init__()
        self.conv = nn.Conv1d(speech_dim, embed_dim, context_frames, padding=context_frames // 2)

    def forward(self, speech: torch.Tensor) -> torch.Tensor:
        return self.conv(speech.transpose(1, 2)).transpose(1, 2)


class Generator(nn.Module):
    """Speech + noise -> pose sequence.

    speech (B, T, speech_dim) and noise z each -> Linear -> leaky ReLU (embed_dim); concatenated
    (2 * embed_dim) -> bidirectional LSTM (hidden_size, num_layers) -> leaky ReLU -> per-frame Linear
    -> pose (B, T, pose_dim). With `skeleton` (see `SkeletonPose`) the last layer keeps the skeleton instead:
    link directions and lengths, positions by forward kinematics. `speech_context_frames` > 1 (not in the paper)
    reads the speech through a temporal convolution of that width instead of the per-frame Linear
    (`speech_embedding`).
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
        speech_context_frames: int = 1,
    ):
        super().__init__()
        self.speech_dim = speech_dim
        self.noise_dim = noise_dim
        self.pose_dim = pose_dim
        self.speech_embed = speech_embedding(speech_dim, embed_dim, speech_context_frames)
        self.noise_embed = nn.Linear(noise_dim, embed_dim)
        self.bilstm = MaskedBiLSTM(2 * embed_dim, hidden_size, num_layers, dropout)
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
        s = F.leaky_relu(
            self.speech_embed(context_speech(self.speech_embed, speech, lengths_cpu)), LEAKY_SLOPE
        )

        h = self.bilstm(torch.cat([s, z], dim=-1), lengths_cpu)
        pose = self.to_pose(F.leaky_relu(h, LEAKY_SLOPE))
        mask = length_mask(lengths_cpu.to(pose.device), max_len)
        return pose * mask.unsqueeze(-1).to(pose.dtype)


def register_pose_statistics(module: nn.Module, pose_statistics: dict | None, pose_dim: int) -> bool:
    """Register `pose_statistics` ({"mean", "std"}, pose_dim values each) as the buffers pose_mean and
    pose_std (std at least 1e-6) of `module`, which standardises its poses with them; False for None."""
    if pose_statistics is None:
        return False
    mean = torch.as_tensor(pose_statistics["mean"], dtype=torch.float32)
    std = torch.as_tensor(pose_statistics["std"], dtype=torch.float32)
    if mean.shape != (pose_dim,) or std.shape != (pose_dim,):
        raise ValueError(
            f"networks.py: pose_statistics need {pose_dim} values each, got {tuple(mean.shape)}, {tuple(std.shape)}"
        )
    module.register_buffer("pose_mean", mean)
    module.register_buffer("pose_std", std.clamp(min=1e-6))
    return True


class Discriminator(nn.Module):
    """(pose, speech) -> per-frame real/fake logit.

    pose (B, T, pose_dim) and speech (B, T, speech_dim) each -> Linear -> leaky ReLU (embed_dim); concatenated
    -> bidirectional LSTM (hidden_size, num_layers) -> per-frame Linear -> logits (B, T). Two options, not in
    the paper, change what the pose's Linear sees (`pose_view`): `pose_statistics` standardises each pose
    dimension; `velocity_std` appends each frame's change from the previous one (zero at the first frame),
    divided by that standard deviation, so that D scores how the poses move as well as where they are.
    `speech_context_frames` as the generator's.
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
        velocity_std: list[float] | None = None,
        speech_context_frames: int = 1,
    ):
        super().__init__()
        self.pose_dim = pose_dim
        self.speech_dim = speech_dim
        # Standardise each pose dimension before scoring (mean 0, std 1 over the training poses), so a joint that
        # moves little (the head's sway under a shared scale) is as visible to D as the wrists.
        self.standardize = register_pose_statistics(self, pose_statistics, pose_dim)
        # The frame-to-frame change too, each dimension over its training std (scaled units per frame), so that
        # too-slow transitions and drifting holds are visible to D, not only the poses they pass through.
        self.velocity = velocity_std is not None
        if self.velocity:
            velocity_std = torch.as_tensor(velocity_std, dtype=torch.float32)
            if velocity_std.shape != (pose_dim,):
                raise ValueError(
                    f"networks.py: velocity_std needs {pose_dim} values, got {tuple(velocity_std.shape)}"
                )
            self.register_buffer("velocity_std", velocity_std.clamp(min=1e-6))
        self.pose_embed = nn.Linear(pose_dim * (2 if self.velocity else 1), embed_dim)
        self.speech_embed = speech_embedding(speech_dim, embed_dim, speech_context_frames)
        self.bilstm = MaskedBiLSTM(2 * embed_dim, hidden_size, num_layers, dropout)
        self.to_logit = nn.Linear(2 * hidden_size, 1)

    def pose_view(self, pose: torch.Tensor) -> torch.Tensor:
        """What the pose's Linear sees: (B, T, pose_dim) poses -> (B, T, pose_dim), or (B, T, 2 pose_dim) with
        the frame-to-frame change appended (`velocity_std`; the change into frame 0 is 0)."""
        # (The change is taken first: the order of the two branches sets the order in which autograd sums
        # their gradients into the poses, and so, to the last bit, the trajectory a seed trains.)
        change = (
            F.pad(pose[:, 1:] - pose[:, :-1], (0, 0, 1, 0)) / self.velocity_std if self.velocity else None
        )
        view = (pose - self.pose_mean) / self.pose_std if self.standardize else pose
        return view if change is None else torch.cat([view, change], dim=-1)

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

        logits = self.to_logit(self.features(pose, speech, lengths_cpu)).squeeze(-1)
        mask = length_mask(lengths_cpu.to(logits.device), max_len)
        return logits * mask.to(logits.dtype)

    def features(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """The LSTM's output before the logit layer, (B, T, 2 hidden_size): what feature matching compares
        (inputs as `forward`'s, checked there)."""
        p = F.leaky_relu(self.pose_embed(self.pose_view(pose)), LEAKY_SLOPE)
        s = F.leaky_relu(self.speech_embed(context_speech(self.speech_embed, speech, lengths)), LEAKY_SLOPE)
        return self.bilstm(torch.cat([p, s], dim=-1), lengths.cpu())

    def scores(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> list:
        """[(logits (B, T), mask (B, T))]: the one time scale this D scores (`WindowedDiscriminator` has more)."""
        logits = self(pose, speech, lengths)
        return [(logits, length_mask(lengths.to(logits.device), pose.shape[1]))]


class WindowMLP(nn.Module):
    """(pose windows, speech windows) -> one real/fake logit per window, each window scored on its own.

    The cheap window head of `WindowedDiscriminator` (`window_head="mlp"`, not in the paper): pose rows
    (B, N, pose_dim) and speech rows (B, N, speech_dim) (`to_windows`) each -> Linear -> leaky ReLU
    (embed_dim); concatenated -> Linear -> leaky ReLU (2 hidden_size) -> Linear -> logits (B, N), zero at
    padded windows. No recurrence across windows (the frame discriminator sees the whole sequence): one
    batched matrix product per layer instead of an LSTM's step-by-step calls. `pose_statistics` as
    `Discriminator`'s.
    """

    def __init__(
        self,
        pose_dim: int,
        speech_dim: int,
        embed_dim: int = 64,
        hidden_size: int = 128,
        pose_statistics: dict | None = None,
    ):
        super().__init__()
        self.pose_dim = pose_dim
        self.speech_dim = speech_dim
        self.standardize = register_pose_statistics(self, pose_statistics, pose_dim)
        self.pose_embed = nn.Linear(pose_dim, embed_dim)
        self.speech_embed = nn.Linear(speech_dim, embed_dim)
        self.hidden = nn.Linear(2 * embed_dim, 2 * hidden_size)
        self.to_logit = nn.Linear(2 * hidden_size, 1)

    def forward(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """pose (B, N, pose_dim), speech (B, N, speech_dim), lengths (B,) windows per sequence ->
        (B, N) logits (real = high), zero at padded windows."""
        check_frames("pose", pose, self.pose_dim)
        check_frames("speech", speech, self.speech_dim)
        if pose.shape[:2] != speech.shape[:2]:
            raise ValueError(
                f"networks.py: pose {tuple(pose.shape)} and speech {tuple(speech.shape)} differ in (B, N)"
            )
        lengths_cpu = check_lengths(lengths, pose.shape[0], pose.shape[1])
        view = (pose - self.pose_mean) / self.pose_std if self.standardize else pose
        p = F.leaky_relu(self.pose_embed(view), LEAKY_SLOPE)
        s = F.leaky_relu(self.speech_embed(speech), LEAKY_SLOPE)
        h = F.leaky_relu(self.hidden(torch.cat([p, s], dim=-1)), LEAKY_SLOPE)
        logits = self.to_logit(h).squeeze(-1)
        return logits * length_mask(lengths_cpu.to(logits.device), pose.shape[1]).to(logits.dtype)

    def scores(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> list:
        """[(logits (B, N), mask (B, N))], as `Discriminator.scores`."""
        logits = self(pose, speech, lengths)
        return [(logits, length_mask(lengths.to(logits.device), pose.shape[1]))]


WINDOW_HEADS = ("lstm", "mlp")


def to_windows(x: torch.Tensor, window: int) -> torch.Tensor:
    """(B, T, C) frames -> (B, ceil(T / window), window * C): each row the `window` consecutive frames it
    covers side by side, the last one zero-padded."""
    pad = (-x.shape[1]) % window
    return F.pad(x, (0, 0, 0, pad)).unflatten(1, (-1, window)).flatten(2)


class WindowedDiscriminator(nn.Module):
    """The frame discriminator plus one per window length: (pose, speech) -> logits at several time scales.

    A window discriminator of length w sees each w consecutive frames of pose and speech as one input row,
    (B, ceil(T / w), w * pose_dim) and (B, ceil(T / w), w * speech_dim) (`to_windows`; a sequence's last
    partial window is masked out, at least one window kept), and scores every window with a head of its own:
    `window_head="lstm"`, a bidirectional LSTM of the same sizes across the windows (`Discriminator`), or
    "mlp", each window on its own by a two-layer perceptron (`WindowMLP`, about a quarter of the cost). A
    stroke's shape and the accent under it are one input there, where the frame discriminator has to assemble
    them over time steps. Not in the paper (`gan.discriminator_windows`, `gan.discriminator_window_head`). The window heads
    standardise as the frame one does and see no frame-to-frame change (the frames of a window show it) and
    their window's speech frames, with no context beyond them.
    """

    def __init__(
        self,
        windows: list[int],
        pose_dim: int = 33,
        speech_dim: int = 6,
        embed_dim: int = 64,
        hidden_size: int = 128,
        num_layers: int = 2,
        pose_statistics: dict | None = None,
        velocity_std: list[float] | None = None,
        speech_context_frames: int = 1,
        window_head: str = "lstm",
    ):
        super().__init__()
        if not windows or any(int(w) < 2 for w in windows):
            raise ValueError(f"networks.py: every window length must be >= 2 frames, got {list(windows)}")
        if window_head not in WINDOW_HEADS:
            raise ValueError(f"networks.py: window_head must be one of {WINDOW_HEADS}, got {window_head!r}")
        self.windows = [int(w) for w in windows]
        sizes = {"embed_dim": embed_dim, "hidden_size": hidden_size, "num_layers": num_layers}
        self.frame = Discriminator(
            pose_dim,
            speech_dim,
            **sizes,
            pose_statistics=pose_statistics,
            velocity_std=velocity_std,
            speech_context_frames=speech_context_frames,
        )

        def head(w: int) -> nn.Module:
            statistics = (
                None
                if pose_statistics is None
                else {k: list(pose_statistics[k]) * w for k in ("mean", "std")}
            )
            if window_head == "mlp":
                return WindowMLP(w * pose_dim, w * speech_dim, embed_dim, hidden_size, statistics)
            return Discriminator(w * pose_dim, w * speech_dim, **sizes, pose_statistics=statistics)

        self.window_heads = nn.ModuleList(head(w) for w in self.windows)

    def forward(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """The frame discriminator's logits (B, T), as `Discriminator.forward`."""
        return self.frame(pose, speech, lengths)

    def features(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """The frame discriminator's features (B, T, 2 hidden_size)."""
        return self.frame.features(pose, speech, lengths)

    def scores(self, pose: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor) -> list:
        """[(logits, mask)] for the frames, then each window length: (B, T) and (B, ceil(T / w))."""
        scored = self.frame.scores(pose, speech, lengths)
        for w, head in zip(self.windows, self.window_heads):
            window_lengths = (lengths.cpu() // w).clamp(min=1)
            scored.extend(head.scores(to_windows(pose, w), to_windows(speech, w), window_lengths))
        return scored
