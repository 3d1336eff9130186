"""A conditional denoising diffusion model of pose sequences given the paper's six prosodic features: a model
beyond the paper, scored in the same Table 1 against the same ceiling (the corpus's true sampler).

Forward process (Ho et al., "Denoising diffusion probabilistic models", NeurIPS 2020), on scaled poses x0
(B, T, D): x_t = sqrt(abar_t) x0 + sqrt(1 - abar_t) eps, eps ~ N(0, I), t = 1 .. `diffusion_steps`, with the
cosine schedule of Nichol & Dhariwal ("Improved denoising diffusion probabilistic models", ICML 2021), which
needs far fewer steps than a linear one. The denoiser predicts x0 itself, not eps, as the motion diffusion
models of Tevet et al. (MDM, ICLR 2023) and DiffuseStyleGesture (Yang et al., IJCAI 2023) do; so its output
layer can be the GAN's skeleton-keeping layer (`networks.SkeletonPose`, `skeleton_output`) and every sample
keeps the bone lengths. The loss is the masked mean squared error of x0 in scaled units.

Denoiser (`Denoiser`): a stack of residual blocks of dilated 1-D convolutions over frames (DiffWave, Kong et
al., ICLR 2021, denoises audio the same way), the diffusion step added to every block as a learned embedding
of its sinusoidal code. Why convolutions rather than a transformer: the training crops are 3 s (60 frames)
and the embedded corpus 1,000 utterances; dilations 1, 2, 4, 8 twice give a receptive field of 61 frames,
the crop, with a few hundred thousand parameters, which trains in minutes on a CPU, where the transformers of
the papers above are sized for tens of hours of capture and a GPU. Every layer is per frame or a convolution
whose padded frames are zeroed after each block, so a sequence gives the same output alone as in a padded
batch.

Sampling: DDIM (Song et al., "Denoising diffusion implicit models", ICLR 2021) with eta = 0 in
`sampling_steps` steps, evenly spaced over the `diffusion_steps`: deterministic given the starting noise
x_T, which is the model's noise (`noise_for`): generation seed k draws its own x_T, so samples differ by seed.
Classifier-free guidance (Ho & Salimans, 2022): with `condition_dropout` > 0 training hides the speech (a
flag channel says so) from that fraction of sequences; `guidance_scale` w > 1 then samples with
x0 = x0_uncond + w (x0_cond - x0_uncond). w = 1 is plain conditional sampling. `guidance_scale` and
`sampling_steps` only change how a trained model samples: a run that changes only them reuses the trained model
(`gesture_lit.workflows.store`), and dev validation samples with fixed settings (`validation_generate`).

Budget: one iteration is `denoising_steps_per_iteration` optimizer steps, each on a fresh random batch (the
data module concatenates them, `batches_per_iteration_of`), so `trainer.max_steps` counts iterations as for
the GANs; an iteration's cost is set to be about the unrolled CGAN's (docs/results.md, "Diffusion").
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F
from torch import nn

from gesture_lit.data.batches import length_mask, masked_mean, split_batch
from gesture_lit.eval.rows import DIFFUSION_ROW
from gesture_lit.models.base import GestureModule, update_moving_average
from gesture_lit.models.networks import SkeletonPose, check_frames, check_lengths

# DDIM steps of dev validation, whatever `sampling_steps` is (`DiffusionModule.validation_generate`).
VALIDATION_SAMPLING_STEPS = 20
# Optimizer steps per iteration, each on a fresh batch (the constructor's default).
DENOISING_STEPS_PER_ITERATION = 8
# Dilations of the residual blocks: twice 1, 2, 4, 8 with kernel 3, a receptive field of 61 frames (3 s).
DILATIONS = (1, 2, 4, 8, 1, 2, 4, 8)


def cosine_alpha_bars(steps: int, offset: float = 0.008) -> torch.Tensor:
    """abar_t for t = 0 .. steps (abar_0 = 1), Nichol & Dhariwal's cosine schedule; each step's beta is capped
    at 0.999 so the last step is not pure division by zero. (steps + 1,) float64."""
    t = torch.arange(steps + 1, dtype=torch.float64) / steps
    f = torch.cos((t + offset) / (1 + offset) * math.pi / 2) ** 2
    alpha_bars = f / f[0]
    betas = (1 - alpha_bars[1:] / alpha_bars[:-1]).clamp(max=0.999)
    return torch.cat([torch.ones(1, dtype=torch.float64), torch.cumprod(1 - betas, 0)])


def step_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    """(B,) diffusion steps -> (B, dim) sinusoidal codes (the transformer's position code over steps)."""
    half = dim // 2
    frequencies = torch.exp(-math.log(10000.0) * torch.arange(half, device=t.device) / half)
    angles = t.float().unsqueeze(1) * frequencies.unsqueeze(0)
    return torch.cat([angles.sin(), angles.cos()], dim=1)


class ResidualBlock(nn.Module):
    """h + conv1x1(SiLU(dilated conv(SiLU(LayerNorm(h) + step)))), per frame apart from the dilated conv."""

    def __init__(self, channels: int, dilation: int):
        super().__init__()
        self.norm = nn.LayerNorm(channels)
        self.step = nn.Linear(channels, channels)
        self.dilated = nn.Conv1d(channels, channels, 3, padding=dilation, dilation=dilation)
        self.out = nn.Conv1d(channels, channels, 1)

    def forward(self, h: torch.Tensor, step: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """h (B, T, C), step (B, C), mask (B, T, 1) -> (B, T, C), zero at padded frames."""
        x = F.silu(self.norm(h) + self.step(step).unsqueeze(1)) * mask
        x = self.out(F.silu(self.dilated(x.transpose(1, 2)))).transpose(1, 2)
        return (h + x) * mask


class Denoiser(nn.Module):
    """(noisy poses x_t (B, T, pose_dim), speech (B, T, speech_dim), speech flag (B,), step t (B,)) -> the
    predicted clean poses x0 (B, T, pose_dim), zero at padded frames. With `skeleton` (see `SkeletonPose`) the
    output layer keeps the skeleton."""

    def __init__(self, speech_dim: int, pose_dim: int, channels: int, skeleton: dict | None = None):
        super().__init__()
        self.speech_dim, self.pose_dim, self.channels = speech_dim, pose_dim, channels
        self.inp = nn.Linear(pose_dim + speech_dim + 1, channels)
        self.step = nn.Sequential(nn.Linear(channels, channels), nn.SiLU(), nn.Linear(channels, channels))
        self.blocks = nn.ModuleList(ResidualBlock(channels, d) for d in DILATIONS)
        self.norm = nn.LayerNorm(channels)
        if skeleton is None:
            self.to_pose = nn.Linear(channels, pose_dim)
        else:
            self.to_pose = SkeletonPose(channels, **skeleton)
            if self.to_pose.pose_dim != pose_dim:
                raise ValueError(
                    f"diffusion.py: the skeleton has {self.to_pose.pose_dim} pose values, pose_dim is {pose_dim}"
                )

    def forward(
        self,
        noisy: torch.Tensor,
        speech: torch.Tensor,
        has_speech: torch.Tensor,
        t: torch.Tensor,
        lengths: torch.Tensor,
    ) -> torch.Tensor:
        check_frames("noisy poses", noisy, self.pose_dim, where="diffusion.py")
        check_frames("speech", speech, self.speech_dim, where="diffusion.py")
        batch_size, max_len, _ = noisy.shape
        lengths_cpu = check_lengths(lengths, batch_size, max_len, where="diffusion.py")
        mask = length_mask(lengths_cpu.to(noisy.device), max_len).unsqueeze(-1).to(noisy.dtype)
        flag = has_speech.to(noisy.dtype).view(-1, 1, 1).expand(batch_size, max_len, 1)
        speech = speech * flag  # hidden speech is zeros, and the flag says so
        h = self.inp(torch.cat([noisy, speech, flag], dim=-1)) * mask
        step = self.step(step_embedding(t, self.channels))
        for block in self.blocks:
            h = block(h, step, mask)
        return self.to_pose(F.silu(self.norm(h))) * mask


class DiffusionModule(GestureModule):
    """See the module docstring. Scaled poses in and out, (B, T, pose_dim) at 20 fps."""

    row = DIFFUSION_ROW

    @classmethod
    def batches_per_iteration_of(cls, hparams) -> int:
        """One fresh random batch for each denoising step of an iteration."""
        return int(hparams.get("denoising_steps_per_iteration", DENOISING_STEPS_PER_ITERATION))

    def __init__(
        self,
        speech_dim: int = 6,
        pose_dim: int = 33,
        channels: int = 128,
        diffusion_steps: int = 100,
        sampling_steps: int = 20,
        denoising_steps_per_iteration: int = DENOISING_STEPS_PER_ITERATION,
        lr: float = 1e-3,
        betas: tuple[float, float] = (0.9, 0.999),
        gradient_clip: float | None = 1.0,
        condition_dropout: float = 0.0,
        guidance_scale: float = 1.0,
        ema_decay: float | None = 0.999,
        skeleton_output: bool = False,
        skeleton: dict | None = None,
        figure_every: int = 1,
        validation_seed: int = 1234,
    ):
        super().__init__(figure_every=figure_every, validation_seed=validation_seed)
        if diffusion_steps < 1 or not 1 <= sampling_steps <= diffusion_steps:
            raise ValueError(
                f"model.sampling_steps must be from 1 to model.diffusion_steps ({diffusion_steps}), got "
                f"{sampling_steps}"
            )
        if denoising_steps_per_iteration < 1:
            raise ValueError(
                f"model.denoising_steps_per_iteration must be >= 1, got {denoising_steps_per_iteration}"
            )
        if not 0.0 <= condition_dropout < 1.0:
            raise ValueError(f"model.condition_dropout must be in [0, 1), got {condition_dropout}")
        if guidance_scale != 1.0 and condition_dropout == 0.0:
            raise ValueError(
                f"model.guidance_scale={guidance_scale} needs a model trained with condition_dropout > 0 "
                "(it never saw speech hidden, so its unconditional prediction is meaningless)"
            )
        if skeleton_output and skeleton is None:
            raise ValueError("model.skeleton_output needs the data's skeleton statistics (skeleton=...)")
        if ema_decay is not None and not 0.0 < ema_decay < 1.0:
            raise ValueError(f"model.ema_decay must be null or in (0, 1), got {ema_decay}")
        betas = tuple(float(b) for b in betas)
        self.save_hyperparameters()
        self.automatic_optimization = False
        self.denoiser = Denoiser(speech_dim, pose_dim, channels, skeleton if skeleton_output else None)
        self.denoiser_ema = None
        if ema_decay:
            self.denoiser_ema = copy.deepcopy(self.denoiser).requires_grad_(False)
            self.register_buffer("ema_updates", torch.zeros((), dtype=torch.long))
        self.register_buffer("alpha_bars", cosine_alpha_bars(diffusion_steps).float(), persistent=False)
        self.steps_per_iteration = denoising_steps_per_iteration  # each on its own batch

    def configure_optimizers(self):
        return torch.optim.Adam(
            self.denoiser.parameters(), lr=self.hparams.lr, betas=tuple(self.hparams.betas)
        )

    # -- generation -------------------------------------------------------------------------------------
    def noise_for(self, batch: dict, generator: torch.Generator | None = None) -> torch.Tensor:
        """The starting noise x_T, (B, T, pose_dim) standard normal (zero at padded frames)."""
        lengths = batch["lengths"]
        max_len = batch["speech"].shape[1]
        noise = torch.randn(len(lengths), max_len, self.hparams.pose_dim, generator=generator)
        return noise * length_mask(lengths.cpu(), max_len).unsqueeze(-1)

    def _predict(self, denoiser, noisy, batch, t, w: float) -> torch.Tensor:
        """x0 predicted at step t (B,), guided with scale w where w != 1."""
        speech, lengths = batch["speech"], batch["lengths"]
        ones = torch.ones(len(lengths), device=noisy.device)
        conditional = denoiser(noisy, speech, ones, t, lengths)
        if w == 1.0:
            return conditional
        unconditional = denoiser(noisy, speech, torch.zeros_like(ones), t, lengths)
        return unconditional + w * (conditional - unconditional)

    @torch.no_grad()
    def generate(
        self,
        batch: dict,
        noise: torch.Tensor | None = None,
        guidance_scale: float | None = None,
        sampling_steps: int | None = None,
    ) -> torch.Tensor:
        """Scaled poses (B, T, pose_dim) for the batch's speech by DDIM (eta = 0) in `sampling_steps` steps (the
        model's setting where None) from x_T = `noise` (drawn if None), guided by `guidance_scale` (likewise),
        with the moving average of the denoiser's weights where `ema_decay` is set."""
        if noise is None:
            noise = self.noise_for(batch)
        denoiser = self.denoiser_ema if self.denoiser_ema is not None else self.denoiser
        hp = self.hparams
        sampling_steps = hp.sampling_steps if sampling_steps is None else sampling_steps
        guidance_scale = hp.guidance_scale if guidance_scale is None else guidance_scale
        steps = torch.linspace(hp.diffusion_steps, 0, sampling_steps + 1).round().long().tolist()
        x = noise.to(self.device)
        for t, t_next in zip(steps[:-1], steps[1:]):
            abar, abar_next = self.alpha_bars[t], self.alpha_bars[t_next]
            x0 = self._predict(denoiser, x, batch, torch.full((len(x),), t, device=x.device), guidance_scale)
            eps = (x - abar.sqrt() * x0) / (1 - abar).sqrt()
            x = abar_next.sqrt() * x0 + (1 - abar_next).sqrt() * eps
        return x0

    def validation_generate(self, batch: dict, noise: torch.Tensor | None) -> torch.Tensor:
        """Dev validation samples unguided in `VALIDATION_SAMPLING_STEPS` steps, whatever `guidance_scale` and
        `sampling_steps` say: those are evaluation settings (a run that changes only them reuses the trained
        model, `gesture_lit.workflows.store`), so the best checkpoint, chosen by validation, must not depend on them."""
        steps = min(VALIDATION_SAMPLING_STEPS, self.hparams.diffusion_steps)
        return self.generate(batch, noise, guidance_scale=1.0, sampling_steps=steps)

    # -- training -----------------------------------------------------------------------------------------
    def _denoising_loss(self, batch: dict) -> torch.Tensor:
        motion, lengths = batch["motion"], batch["lengths"]
        mask = length_mask(lengths, motion.shape[1])
        t = torch.randint(1, self.hparams.diffusion_steps + 1, (len(motion),), device=motion.device)
        abar = self.alpha_bars[t].view(-1, 1, 1)
        eps = torch.randn_like(motion) * mask.unsqueeze(-1)
        noisy = abar.sqrt() * motion + (1 - abar).sqrt() * eps
        has_speech = (torch.rand(len(motion), device=motion.device) >= self.hparams.condition_dropout).float()
        predicted = self.denoiser(noisy, batch["speech"], has_speech, t, lengths)
        return masked_mean(((predicted - motion) ** 2).mean(-1), mask)

    def training_step(self, batch: dict, batch_idx: int) -> None:
        iteration = self.iteration + 1  # the one this step runs (its optimizer steps advance global_step)
        optimizer = self.optimizers()
        losses = []
        for part in split_batch(batch, self.steps_per_iteration):
            loss = self._denoising_loss(part)
            self.check_finite(denoising_loss=loss)
            optimizer.zero_grad()
            self.manual_backward(loss)
            if self.hparams.gradient_clip:
                self.clip_gradients(
                    optimizer, gradient_clip_val=self.hparams.gradient_clip, gradient_clip_algorithm="norm"
                )
            optimizer.step()
            if self.denoiser_ema is not None:
                update_moving_average(
                    self.denoiser_ema, self.denoiser, self.hparams.ema_decay, self.ema_updates
                )
            losses.append(loss.detach())
        loss = torch.stack(losses).mean()
        # the epoch mean for metrics.json (training.final_train_stats reads train/*_epoch); TensorBoard gets
        # each iteration's value
        self.log(
            "train/denoising_loss_epoch",
            loss,
            on_step=False,
            on_epoch=True,
            logger=False,
            batch_size=len(part["lengths"]),
        )
        self.log_scalars({"train/denoising_loss": loss}, iteration, every=self.trainer.log_every_n_steps)
