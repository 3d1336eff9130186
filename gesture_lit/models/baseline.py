"""Deterministic baseline: Kucherenko et al. 2019 (IVA), "Analyzing input and output representations for
speech-driven gesture generation".

Two stages, both frame by frame at 20 fps:

    1. Denoising autoencoder:  pose (33) + noise -> MotionEncoder -> repr (16) -> MotionDecoder -> pose (33)
    2. Speech encoder:         speech window around t (61 frames x 26 MFCCs) -> SpeechEncoder -> repr (16)

At test time the stages are chained: pose_t = MotionDecoder(SpeechEncoder(window of speech around t)).
The speech encoder learns to hit the (frozen) motion encoder's representation of the real pose, so it only has
to predict a compact, denoised code instead of all 33 coordinates.

Pure torch modules first, then one thin LightningModule (`BaselineModule`) holding the two-stage training.
"""

from collections.abc import Sequence

import torch
from torch import nn

from gesture_lit.data.batches import length_mask, masked_mean
from gesture_lit.models.base import GestureModule
from gesture_lit.models.networks import check_frames, check_lengths


class MotionEncoder(nn.Module):
    """Per-frame pose -> compact representation: Linear -> tanh -> Linear -> tanh.

    pose (..., pose_dim) -> repr (..., repr_dim), values in (-1, 1).

    Defaults for 33-dim poses (11 joints x 3D positions): the original went 192 -> 384 -> 325 on 64-joint
    poses; copying that ratio would make the code wider than the pose. Our poses are small and highly
    redundant (fixed bone lengths leave about two angles per bone, ~20 degrees of freedom for 10 bones, and
    arm joints move together), so a hidden layer of 128 (~4x the pose, enough width for the non-linear
    fold) and a 16-dim bottleneck (about half the pose) force the code to drop jitter and keep the main
    modes of upper-body variation, which is the point of the representation.
    """

    def __init__(self, pose_dim: int = 33, hidden_dim: int = 128, repr_dim: int = 16):
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(pose_dim, hidden_dim), nn.Tanh(), nn.Linear(hidden_dim, repr_dim), nn.Tanh()
        )

    def forward(self, pose: torch.Tensor) -> torch.Tensor:
        return self.net(pose)


class MotionDecoder(nn.Module):
    """Mirror of MotionEncoder: repr (..., repr_dim) -> Linear -> tanh -> Linear -> pose (..., pose_dim)."""

    def __init__(self, pose_dim: int = 33, hidden_dim: int = 128, repr_dim: int = 16):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(repr_dim, hidden_dim), nn.Tanh(), nn.Linear(hidden_dim, pose_dim))

    def forward(self, representation: torch.Tensor) -> torch.Tensor:
        return self.net(representation)


def speech_windows(
    speech: torch.Tensor, lengths: torch.Tensor, context: int, silence: torch.Tensor
) -> torch.Tensor:
    """All centred windows of a padded speech batch.

    speech (B, T, F), lengths (B,), odd `context`, silence (F,) -> windows (B, T, context, F) where
    windows[b, t, k] = speech[b, t - context // 2 + k] for frames inside [0, lengths[b]) and `silence`
    elsewhere. Padded frames after a sequence's length count as outside too, so a sequence's windows do not
    depend on what it is batched with. The centre step (k = context // 2) is frame t itself.
    """
    if context < 1 or context % 2 == 0:
        raise ValueError(f"baseline.py: context must be a positive odd number of frames, got {context}")
    batch_size, max_len, feature_dim = speech.shape
    silence = silence.to(speech.dtype).expand(feature_dim)
    real = length_mask(lengths, max_len).unsqueeze(-1)  # (B, T, 1)
    speech = torch.where(real, speech, silence)
    half = context // 2
    edge = silence.expand(batch_size, half, feature_dim)
    padded = torch.cat([edge, speech, edge], dim=1)  # (B, T + context - 1, F)
    # unfold puts the window axis last: (B, T, F, context) -> (B, T, context, F)
    return padded.unfold(1, context, 1).permute(0, 1, 3, 2)


class SpeechEncoder(nn.Module):
    """Speech around each frame -> motion representation of that frame.

    speech (B, T, speech_dim), lengths (B,) -> repr (B, T, repr_dim); padded frames come out as zeros.

    For each real frame t the window of `context` speech frames centred on t (silence beyond the sequence
    edges, see `speech_windows`) goes through `num_dense_layers` x [Linear(hidden_dim) -> BatchNorm -> ReLU
    -> Dropout] applied to every context step, then a GRU(hidden_dim) reads the steps in time order and its
    last state -> Linear -> repr_dim. Only real frames are processed, as one batch of N = sum(lengths)
    window sequences. In eval mode the windows are processed in chunks of `eval_chunk_windows` to bound
    memory (the result does not depend on chunking there: batch norm uses its running statistics). Training
    processes all windows at once, so batch norm sees the whole batch; keep training segments short
    (activation memory ~ N * context * hidden_dim * 4 bytes * ~4 tensors per dense layer).

    `silence` is the feature vector meaning "no speech" used for padding: a scalar broadcast to every
    feature or a (speech_dim,) vector. Default -1.0, the bottom of the min-max scaled (-1, 1) range.
    """

    def __init__(
        self,
        speech_dim: int = 26,
        repr_dim: int = 16,
        hidden_dim: int = 256,
        context: int = 61,
        num_dense_layers: int = 3,
        dropout: float = 0.1,
        silence: float | Sequence[float] = -1.0,
        eval_chunk_windows: int = 8192,
    ):
        super().__init__()
        if context < 1 or context % 2 == 0:
            raise ValueError(f"baseline.py: context must be a positive odd number of frames, got {context}")
        silence = torch.as_tensor(silence, dtype=torch.float32).reshape(-1)
        if silence.numel() not in (1, speech_dim):
            raise ValueError(
                f"baseline.py: silence must be a scalar or have {speech_dim} values, got {silence.numel()}"
            )
        self.speech_dim = speech_dim
        self.context = context
        self.eval_chunk_windows = eval_chunk_windows
        self.register_buffer("silence", silence.expand(speech_dim).clone())
        layers = []
        in_dim = speech_dim
        for _ in range(num_dense_layers):
            layers += [
                nn.Linear(in_dim, hidden_dim),
                nn.BatchNorm1d(hidden_dim),
                nn.ReLU(),
                nn.Dropout(dropout),
            ]
            in_dim = hidden_dim
        self.dense = nn.Sequential(*layers)
        self.gru = nn.GRU(in_dim, hidden_dim, batch_first=True)
        self.out = nn.Linear(hidden_dim, repr_dim)

    def encode_windows(self, windows: torch.Tensor) -> torch.Tensor:
        """(N, context, speech_dim) window sequences -> (N, repr_dim)."""
        n, steps, feature_dim = windows.shape
        per_step = self.dense(windows.reshape(n * steps, feature_dim)).reshape(n, steps, -1)
        _, last_state = self.gru(per_step)  # (1, N, hidden)
        return self.out(last_state[-1])

    def forward(self, speech: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        check_frames("speech", speech, self.speech_dim, where="baseline.py")
        check_lengths(lengths, speech.shape[0], speech.shape[1], where="baseline.py")
        mask = length_mask(lengths, speech.shape[1])
        windows = speech_windows(speech, lengths, self.context, self.silence)[mask]  # (N, context, F)
        if self.training:
            encoded = self.encode_windows(windows)
        else:
            chunks = windows.split(self.eval_chunk_windows)
            encoded = torch.cat([self.encode_windows(chunk) for chunk in chunks])
        result = encoded.new_zeros(*mask.shape, encoded.shape[-1])
        result[mask] = encoded
        return result


def add_pose_noise(
    pose: torch.Tensor, mask: torch.Tensor, scale: float, std: torch.Tensor | None = None
) -> torch.Tensor:
    """Denoising-autoencoder input: pose (B, T, D) + N(0, (scale * std_d)^2) per dimension d.

    `std` (D,) is the per-dimension standard deviation of the poses; when None it is computed over the real
    frames of this batch (given by `mask` (B, T)). Padded frames get noise too; callers mask them out.
    """
    if std is None:
        std = pose[mask].std(dim=0, correction=0)
    return pose + torch.randn_like(pose) * (scale * std)


class BaselineModule(GestureModule):
    """Two-stage training of the Kucherenko et al. 2019 baseline, one optimizer step per training_step.

    Iterations 0 .. autoencoder_iterations - 1 train MotionEncoder + MotionDecoder as a denoising
    autoencoder (MSE of the reconstruction of the clean pose, padded frames masked out); later iterations
    train SpeechEncoder with MSE between SpeechEncoder(speech) and the frozen MotionEncoder(pose).
    The iteration is Lightning's global_step, so resuming from a checkpoint resumes the right stage.

    Batch: dict with "speech" (B, T, 6), "mfcc" (B, T, 26), "motion" (B, T, pose_dim) float, all scaled to
    (-1, 1) and zero-padded after "lengths" (B,) int64; "names" list[str]. `speech_feature` names the key that
    feeds the speech encoder ("mfcc" or "speech"); `speech_dim` must match it.

    `pose_std`: per-dimension std of the (scaled) training poses for the autoencoder's input noise; None
    computes it over each training batch's real frames.

    `max_train_frames`: the speech stage trains on at most this many randomly chosen real frames of each
    batch (each frame is a 61-step GRU sequence, so a full batch of whole utterances costs seconds per
    step on a CPU); None uses every frame. The autoencoder stage always uses every frame.

    Validation (dev KDE, MSE in file units, figures) is `GestureModule`'s.
    """

    is_generative = False
    row = "Baseline"
    steps_per_iteration = 1  # optimizer steps (global_step increments) per training iteration

    @classmethod
    def data_arguments(cls, hparams, data) -> dict:
        """The sizes, the speech size being that of `speech_feature` (the MFCCs by default)."""
        arguments = super().data_arguments(hparams, data)
        if hparams.get("speech_feature", "mfcc") == "mfcc":
            arguments["speech_dim"] = data.settings.n_mfcc
        return arguments

    def __init__(
        self,
        speech_dim: int = 26,
        pose_dim: int = 33,
        ae_hidden: int = 128,
        repr_dim: int = 16,
        speech_hidden: int = 256,
        context: int = 61,
        dropout: float = 0.1,
        input_noise: float = 0.05,
        lr_autoencoder: float = 1e-4,
        lr_speech: float = 1e-3,
        autoencoder_iterations: int = 5000,
        speech_feature: str = "mfcc",
        num_dense_layers: int = 3,
        silence: float | Sequence[float] = -1.0,
        pose_std: Sequence[float] | None = None,
        max_train_frames: int | None = 2048,
        figure_every: int = 1,
        validation_seed: int = 1234,
    ):
        super().__init__(figure_every=figure_every, validation_seed=validation_seed)
        if speech_feature not in ("mfcc", "speech"):
            raise ValueError(
                f"baseline.py: speech_feature must be 'mfcc' or 'speech', got {speech_feature!r}"
            )
        if autoencoder_iterations < 0:
            raise ValueError(
                f"baseline.py: autoencoder_iterations must be >= 0, got {autoencoder_iterations}"
            )
        self.save_hyperparameters()
        self.automatic_optimization = False
        self.speech_feature = speech_feature
        self.pose_dim = pose_dim
        self.input_noise = input_noise
        self.autoencoder_iterations = autoencoder_iterations
        self.motion_encoder = MotionEncoder(pose_dim, ae_hidden, repr_dim)
        self.motion_decoder = MotionDecoder(pose_dim, ae_hidden, repr_dim)
        self.speech_encoder = SpeechEncoder(
            speech_dim, repr_dim, speech_hidden, context, num_dense_layers, dropout, silence
        )
        if pose_std is not None:
            pose_std = torch.as_tensor(pose_std, dtype=torch.float32)
            if pose_std.shape != (pose_dim,):
                raise ValueError(
                    f"baseline.py: pose_std must have {pose_dim} values, got {tuple(pose_std.shape)}"
                )
        self.register_buffer("pose_std", pose_std)

    def configure_optimizers(self):
        autoencoder_params = [*self.motion_encoder.parameters(), *self.motion_decoder.parameters()]
        return [
            torch.optim.Adam(autoencoder_params, lr=self.hparams.lr_autoencoder),
            torch.optim.Adam(self.speech_encoder.parameters(), lr=self.hparams.lr_speech),
        ]

    def _speech_inputs(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """batch -> speech (B, T, F), lengths (B,), mask (B, T) True on real frames."""
        for key in (self.speech_feature, "lengths"):
            if key not in batch:
                raise KeyError(f"baseline.py: batch has no key {key!r} (keys: {sorted(batch)})")
        speech, lengths = batch[self.speech_feature], batch["lengths"]
        check_frames(
            f"batch[{self.speech_feature!r}]", speech, self.speech_encoder.speech_dim, where="baseline.py"
        )
        check_lengths(lengths, speech.shape[0], speech.shape[1], where="baseline.py")
        return speech, lengths, length_mask(lengths, speech.shape[1])

    def _motion(self, batch: dict, speech: torch.Tensor) -> torch.Tensor:
        """batch -> motion (B, T, pose_dim), checked against the speech's (B, T)."""
        if "motion" not in batch:
            raise KeyError(f"baseline.py: batch has no key 'motion' (keys: {sorted(batch)})")
        motion = batch["motion"]
        check_frames("batch['motion']", motion, self.pose_dim, where="baseline.py")
        if motion.shape[:2] != speech.shape[:2]:
            raise ValueError(
                f"baseline.py: batch[{self.speech_feature!r}] {tuple(speech.shape)} and batch['motion'] "
                f"{tuple(motion.shape)} differ in (B, T)"
            )
        return motion

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        speech, lengths, mask = self._speech_inputs(batch)
        motion = self._motion(batch, speech)
        autoencoder_opt, speech_opt = self.optimizers()
        # Lightning (>= 2.2) keeps each submodule's train/eval mode as found: set what this stage needs.
        if self.global_step < self.autoencoder_iterations:
            self.motion_encoder.train()
            self.motion_decoder.train()
            noisy = add_pose_noise(motion, mask, self.input_noise, self.pose_std)
            reconstruction = self.motion_decoder(self.motion_encoder(noisy))
            loss = masked_mean((reconstruction - motion) ** 2, mask)
            optimizer, name = autoencoder_opt, "train/ae_loss"
        else:
            self.motion_encoder.eval()
            self.speech_encoder.train()
            windows = speech_windows(
                speech, lengths, self.speech_encoder.context, self.speech_encoder.silence
            )
            windows, poses = windows[mask], motion[mask]
            limit = self.hparams.max_train_frames
            if limit is not None and len(poses) > limit:
                keep = torch.randperm(len(poses), device=poses.device)[:limit]
                windows, poses = windows[keep], poses[keep]
            with torch.no_grad():
                target = self.motion_encoder(poses)
            loss = ((self.speech_encoder.encode_windows(windows) - target) ** 2).mean()
            optimizer, name = speech_opt, "train/speech_loss"
        self.check_finite(**{name.split("/")[-1]: loss})
        optimizer.zero_grad()
        self.manual_backward(loss)
        optimizer.step()
        self.log(name, loss.detach(), on_step=True, on_epoch=False, logger=False, batch_size=motion.shape[0])
        self.log_scalars({name: loss.detach()}, self.iteration, every=self.trainer.log_every_n_steps)
        return loss.detach()

    @torch.no_grad()
    def generate(self, batch: dict, noise: torch.Tensor | None = None) -> torch.Tensor:
        """batch -> poses (B, T, pose_dim) = MotionDecoder(SpeechEncoder(speech)); padded frames zero.

        `noise` is accepted for interface compatibility with the generative models and ignored. Call in
        eval mode (dropout and batch-norm batch statistics would otherwise make it random).
        """
        speech, lengths, mask = self._speech_inputs(batch)
        poses = self.motion_decoder(self.speech_encoder(speech, lengths))
        return poses * mask.unsqueeze(-1).to(poses.dtype)
