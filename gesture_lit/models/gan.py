"""The conditional GAN of Wu et al. (2021), trained by their simplified unrolled-GAN schedule (Algorithm 1).

One training iteration (one `training_step` call):
1. one discriminator step on a random batch: real poses against G(z, s) for the batch's speech s;
2. save D's parameters (and, in the paper's style, its optimizer state);
3. `unroll_steps` more D steps, each on a fresh random batch with fresh noise;
4. one generator step against the unrolled D, with the non-saturating loss (no backpropagation through the
   unrolled steps: the paper's simplification of Metz et al.'s unrolled GAN);
5. restore D to what was saved, so the unrolled steps only shaped G's update.
`unroll_steps = 0` is a plain conditional GAN.

Options that are not in the paper (off in `experiment=paper`):
- `skeleton_output`: G's last layer keeps the skeleton (`networks.SkeletonPose`: link directions and lengths
  in the training data's ranges, positions by forward kinematics) instead of 33 free coordinates;
- `ema_decay`: evaluation and generation use an exponential moving average of G's weights (updated after
  every G step, with a warm-up `min(decay, (1 + n) / (ema_warmup + n))` after n updates); training uses G;
- `mode_seeking_weight`: G's loss adds weight / (ratio + 1e-5), ratio = mean |G(s, z1) - G(s, z2)| /
  mean |z1 - z2| over two noise draws for the same speech (Mao et al., "Mode seeking generative adversarial
  networks for diverse image synthesis", CVPR 2019): a generator that ignores its noise pays for it;
- `variety_weight`: G's loss adds weight x the mean absolute error (scaled units) between the real motion and
  the closest of `variety_samples` samples for its speech (the "variety loss" of Gupta et al., "Social GAN",
  CVPR 2018): a direct signal of what the real motion is, which does not average G's modes together;
  `variety_window` frames makes the closest sample a choice per window of that many frames instead of per
  sequence, so that the samples cover each phrase's mode on its own rather than one combination per crop;
- `lr_schedule`: "cosine" anneals both learning rates from their values to 0 over `lr_schedule_iterations`
  (the paper keeps them constant);
- `discriminator_standardize`: D standardises each pose dimension before scoring;
- `discriminator_velocity`: D also sees each frame's change from the previous frame, standardised
  (`networks.Discriminator.pose_view`): how the poses move, not only which poses occur;
- `discriminator_windows`: D also scores windows of these many frames, each window one input row of its own
  bidirectional LSTM (`networks.WindowedDiscriminator`); D's and G's adversarial losses are the weighted mean
  over the time scales of each scale's per-frame (per-window) loss, the frames' weight 1 and each window
  length's `discriminator_window_weight`; `discriminator_window_head` "mlp" scores each window on its own by a
  two-layer perceptron instead (`networks.WindowMLP`);
- `mismatched_speech_weight`: a matching-aware D (Reed et al., "Generative adversarial text to image
  synthesis", ICML 2016): real poses with another sequence's speech are fakes too, so D must judge whether
  the motion answers *this* speech, not only whether it is real motion;
- `speech_context_frames`: G and D read each frame's speech with the frames around it (a temporal
  convolution, `networks.speech_embedding`), so an accent is one input, not a bump to be found over time steps;
- `feature_matching_weight`: G's loss adds weight x the mean squared difference between the mean over real
  frames and the mean over generated frames of D's LSTM features (Salimans et al., "Improved techniques for
  training GANs", NeurIPS 2016): a signal that does not vanish where D is sure of itself;
- `r1_weight`: D's loss adds weight / 2 x the squared gradient of D's real-frame logits with respect to the
  real poses, per real frame (the R1 penalty of Mescheder et al., "Which training methods for GANs do actually
  converge?", ICML 2018): D cannot grow steep around the real motion, so a D that takes many lasting steps
  still gives G a gradient (`r1_penalty`); `r1_lazy`: only in the first D step of each iteration, at (1 + k) x
  the weight (the lazy regularisation of Karras et al., "Analyzing and improving the image quality of
  StyleGAN", CVPR 2020), for one second backward pass per iteration instead of 1 + k.

`unroll_style` says what happens to the unrolled steps:
- "paper": as above (Algorithm 1): fresh batches and noise, D's parameters and optimizer state restored.
- "official": what the authors' released code computes. It takes its backup as `D.state_dict()`, which holds
  references to the live parameter tensors, not copies; the optimizer's in-place updates change the
  "backup" too, so its later `load_state_dict` restores nothing. Every unrolled step reuses the first batch
  and its fakes, and nothing is restored: D takes 1 + k lasting steps per G step, all on one batch.
- "same_batch": the unrolled steps on the first batch and its fakes, D's parameters restored but not its
  optimizer state (Adam's moments keep the unrolled updates): what this project called "official" before
  the backup's aliasing was noticed; kept to compare against.
- "kept": the paper's data flow (fresh batches and noise) with nothing restored: a plain CGAN that takes
  1 + k D steps per G step. Against "paper" it separates unrolling from merely training D more (Table 1's
  ablation row "CGAN (k D steps kept)").

Losses are per-frame binary cross-entropy on the discriminator's logits, padded frames masked out. Every
optimizer step goes through `self.optimizers()`, so Lightning's `global_step` advances by
`steps_per_iteration = unroll_steps + 2` per iteration (`iteration` converts back).
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F

from gesture_lit.data.batches import length_mask, masked_mean, split_batch
from gesture_lit.eval.rows import row_name
from gesture_lit.models.base import GestureModule, update_moving_average
from gesture_lit.models.networks import WINDOW_HEADS, Discriminator, Generator, WindowedDiscriminator
from gesture_lit.models.noise import make_noise

UNROLL_STYLES = ("paper", "official", "same_batch", "kept")
# styles whose unrolled steps draw fresh batches (the others reuse the first batch and its fakes)
FRESH_BATCH_STYLES = ("paper", "kept")
# styles that restore D's parameters after G's step
RESTORING_STYLES = ("paper", "same_batch")
LR_SCHEDULES = ("constant", "cosine")


def closest_sample_error(errors: torch.Tensor, mask: torch.Tensor, window: int | None = None) -> torch.Tensor:
    """The variety loss's error per sequence: the closest sample's mean error, (B,).

    errors: (n_samples, B, T) error of each sample at each frame; mask: (B, T), true on real frames.
    window: None takes the closest sample over the whole sequence (Gupta et al. 2018); a number of frames cuts
    the sequence into windows of that length (the last one shorter), takes the closest sample in each and
    averages the windows weighted by their real frames.
    """
    weights = mask.to(errors.dtype)
    if window is None:
        per_sequence = (errors * weights).sum(-1) / weights.sum(-1).clamp(min=1)  # (n_samples, B)
        return per_sequence.min(dim=0).values
    pad = (-errors.shape[-1]) % window
    errors = F.pad(errors * weights, (0, pad)).unflatten(-1, (-1, window)).sum(-1)  # (n_samples, B, W)
    frames = F.pad(weights, (0, pad)).unflatten(-1, (-1, window)).sum(-1)  # (B, W)
    closest = (errors / frames.clamp(min=1)).min(dim=0).values  # (B, W)
    return (closest * frames).sum(-1) / frames.sum(-1).clamp(min=1)


def adversarial_loss(scored: list, real: bool, window_weight: float = 1.0) -> torch.Tensor:
    """The binary cross-entropy of D's logits against real (1) or fake (0), the mean over real frames (windows)
    of each time scale, averaged over the scales with weight 1 for the frames (the first) and `window_weight`
    for each window length. scored: [(logits (B, T_s), mask (B, T_s))], as `networks.Discriminator.scores`
    gives."""
    losses = [
        masked_mean(
            F.binary_cross_entropy_with_logits(
                logits, torch.ones_like(logits) if real else torch.zeros_like(logits), reduction="none"
            ),
            mask,
        )
        for logits, mask in scored
    ]
    if len(losses) == 1:
        return losses[0]
    weights = torch.tensor([1.0] + [window_weight] * (len(losses) - 1), dtype=losses[0].dtype)
    return (torch.stack(losses) * weights.to(losses[0].device)).sum() / weights.sum()


def mismatched_speech(speech: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Each sequence's speech replaced by the next sequence's in the batch (the last takes the first's), for
    the matching-aware discriminator (Reed et al. 2016): speech (B, T, speech_dim), lengths (B,) -> the
    rolled speech and the lengths both sequences cover, min(own, other's). Needs B >= 2."""
    return speech.roll(-1, dims=0), torch.minimum(lengths, lengths.roll(-1, dims=0))


def shifted_pairs(
    motion: torch.Tensor, speech: torch.Tensor, lengths: torch.Tensor, shift: int
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Each sequence's own motion and speech, `shift` frames out of step: the even sequences' motion late
    (frame t + shift with speech frame t), the odd ones' early. motion (B, T, pose_dim), speech (B, T,
    speech_dim), lengths (B,) -> the pairs, zero-padded to T, and their lengths max(length - shift, 1)."""
    if not 1 <= shift < motion.shape[1]:
        raise ValueError(f"a shift of {shift} frames needs 1 <= shift < T = {motion.shape[1]}")
    late = torch.arange(len(lengths), device=motion.device) % 2 == 0
    moved = torch.where(late[:, None, None], motion[:, shift:], motion[:, :-shift])
    heard = torch.where(late[:, None, None], speech[:, :-shift], speech[:, shift:])
    pad = (0, 0, 0, shift)
    return F.pad(moved, pad), F.pad(heard, pad), (lengths - shift).clamp(min=1)


def r1_penalty(real_scored: list, real_poses: torch.Tensor) -> torch.Tensor:
    """The R1 penalty (Mescheder et al. 2018) before its weight gamma / 2: the squared gradient of D's logits on
    the real frames with respect to the real poses (B, T, pose_dim, scaled units), summed over the pose values
    and divided by the real frames. `real_scored` is D's [(logits, mask)] of each time scale for those poses
    (`networks.Discriminator.scores`); every scale's masked logits are summed. Kept in the graph, so that D's
    step descends it (a second backward through D)."""
    total = sum((logits * mask).sum() for logits, mask in real_scored)
    (gradient,) = torch.autograd.grad(total, real_poses, create_graph=True)
    return gradient.pow(2).sum() / real_scored[0][1].sum().clamp(min=1)


def feature_matching_distance(real: torch.Tensor, fake: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Feature matching's distance (Salimans et al. 2016): the mean over feature dimensions of the squared
    difference between the mean real and the mean generated feature vector, each mean over the real frames of
    the batch. real, fake: (B, T, C) D features; mask: (B, T), true on real frames. Returns a scalar."""
    weights = mask.unsqueeze(-1).to(fake.dtype)
    frames = weights.sum().clamp(min=1)
    return (((real * weights).sum((0, 1)) - (fake * weights).sum((0, 1))) / frames).pow(2).mean()


class GanModule(GestureModule):
    """Conditional GAN on (speech, pose) sequences.

    Args:
        speech_dim, pose_dim: input and output sizes per frame (set from the data by the training script).
        noise_dim: size of the noise vector z (10 in the paper).
        embed_dim, hidden_size, num_layers: network sizes (64, 128, 2 in the paper), used by both G and D.
        lr_generator, lr_discriminator: Adam learning rates (1e-4 both in the paper).
        betas: Adam (beta1, beta2).
        unroll_steps: extra discriminator steps per iteration whose result is discarded after G's step.
        unroll_style: "paper" (fresh batch and noise per unrolled step, D and its optimizer state restored),
            "official" (what the authors' code computes: 1 + k lasting D steps on one batch and its fakes) or
            "same_batch" (one batch and its fakes, D's parameters restored, its optimizer state kept) or
            "kept" (fresh batches and noise, nothing restored: 1 + k lasting D steps per G step).
        gradient_clip: max gradient norm for both networks; None disables clipping.
        train_noise: noise kind during training ("repeat": one z per sequence, as in the paper).
        eval_noise: noise kind for generation and test ("variating" is Algorithm 2, the Proposed rows). Dev
            validation, which picks the best checkpoint, uses `train_noise`: the unrolled CGAN and the
            Proposed rows are one trained model, whichever of them trains it.
        F: Algorithm 2's chunk length, in frames at the data's frame rate (20 fps: F = 40 is 2 s), the config's
            `noise.F`: variating noise draws or repeats a vector every F frames. None where the run's noise is
            repeat (conf/noise/repeat.yaml sets none): generating with variating noise then needs an F given.
        p_repeat: Algorithm 2's probability that a chunk repeats the previous chunk's vector (None as F).
        skeleton_output: G ends in the skeleton-keeping layer; needs `skeleton`.
        skeleton: the data's skeleton statistics (`GestureDataModule.skeleton_statistics`, set by the
            training script like the dimensions).
        ema_decay: None (paper) or the decay of the moving average of G's weights used for evaluation.
        ema_warmup: the average's warm-up, rate min(ema_decay, (1 + n) / (ema_warmup + n)) after n G steps
            (`base.update_moving_average`): until ema_decay caps it, the average spans about the last
            n / (ema_warmup - 1) G steps; > 1.
        mode_seeking_weight: weight of the mode-seeking term in G's loss (0 in the paper).
        variety_weight, variety_samples: weight of the variety term in G's loss (0 in the paper) and how many
            samples per speech it takes the closest of.
        variety_window: None (the closest sample over the whole sequence, as Gupta et al.) or a window length
            in frames: the sequence is cut into windows of this many frames (the last one shorter), the closest
            sample is taken in each window, and a sequence's error is its windows' frame-weighted mean.
        lr_schedule, lr_schedule_iterations: "constant" (paper) or "cosine" (both rates times
            0.5 (1 + cos(pi n / N)) in iteration n, N = lr_schedule_iterations; `learning_rate_factor`).
        discriminator_standardize: D standardises each pose dimension (training mean and std) before scoring;
            needs `pose_statistics` (`GestureDataModule.pose_statistics`, set by the training script).
        discriminator_velocity: D also sees each frame's change from the previous one over its training std
            (`pose_statistics["velocity_std"]`).
        discriminator_windows: None or [] (paper: D scores frames) or window lengths in frames (each >= 2):
            D also scores every window of that many frames (`networks.WindowedDiscriminator`).
        discriminator_window_weight: each window length's weight in D's and G's adversarial losses, the frames'
            being 1 (`adversarial_loss`).
        discriminator_window_head: "lstm" (a bi-LSTM across each length's windows) or "mlp" (each window on
            its own, `networks.WindowMLP`: 1.18x the frame D against 1.73x, benchmarks/bench_window_heads.py).
        mismatched_speech_weight: weight of the matching-aware term in D's loss (0 in the paper; Reed et al.
            2016): real poses paired with another sequence's speech (`mismatched_speech`) are fakes too, and D's
            loss is loss_real + (loss_fake + w loss_mismatched) / (1 + w).
        mismatched_speech_shift: 0 (Reed et al.): the mismatched pairs take the next sequence's speech; a
            number of frames: each sequence's own speech that many frames out of step (`shifted_pairs`), so D
            learns when, not only whether, the motion answers the speech.
        feature_matching_weight: weight of feature matching in G's loss (0 in the paper): the mean squared
            difference of the real and generated frames' mean D features (`networks.Discriminator.features`).
        r1_weight: weight gamma of the R1 penalty in D's loss (0 in the paper; Mescheder et al. 2018):
            gamma / 2 x the squared gradient of D's real logits with respect to the real poses (`r1_penalty`).
        r1_lazy: the R1 penalty in the first D step of each iteration only, at (1 + unroll_steps) x r1_weight.
        speech_context_frames: 1 (paper: a per-frame Linear) or an odd number of frames: G and D read the speech
            through a temporal convolution of that width (`networks.speech_embedding`).
        figure_every, validation_seed, validation_samples: see `GestureModule`.
    """

    @classmethod
    def table_row(cls, hparams) -> str:
        """The row of `row_name` these arguments score: CGAN* / Unrolled-CGAN* with one noise vector per
        sequence, Proposed (F=<F>)** with variating noise, and the ablation rows (unroll_style, train_noise)."""
        unrolled = (hparams.get("unroll_steps") or 0) > 0
        return row_name(
            True,
            unrolled,
            hparams.get("eval_noise") == "variating",
            hparams.get("F"),
            hparams.get("unroll_style", "paper"),
            hparams.get("train_noise") == "variating",
        )

    @classmethod
    def batches_per_iteration_of(cls, hparams) -> int:
        """k + 1 batches an iteration in the styles that draw fresh ones (`FRESH_BATCH_STYLES`): the first for D's
        step and G's, one for each of the k unrolled D steps; the official and same-batch styles reuse the
        first."""
        steps = hparams.get("unroll_steps") or 0
        return steps + 1 if hparams.get("unroll_style", "paper") in FRESH_BATCH_STYLES else 1

    @classmethod
    def data_arguments(cls, hparams, data) -> dict:
        """The base's, and the pose statistics the standardising or velocity-seeing D
        (`discriminator_standardize`, `discriminator_velocity`) is built from."""
        arguments = super().data_arguments(hparams, data)
        if hparams.get("discriminator_standardize") or hparams.get("discriminator_velocity"):
            arguments["pose_statistics"] = data.pose_statistics()
        return arguments

    def __init__(
        self,
        speech_dim: int = 6,
        pose_dim: int = 33,
        noise_dim: int = 10,
        embed_dim: int = 64,
        hidden_size: int = 128,
        num_layers: int = 2,
        lr_generator: float = 1e-4,
        lr_discriminator: float = 1e-4,
        betas: tuple[float, float] = (0.9, 0.999),
        unroll_steps: int = 0,
        unroll_style: str = "paper",
        gradient_clip: float | None = None,
        train_noise: str = "repeat",
        eval_noise: str = "repeat",
        F: int | None = 40,
        p_repeat: float | None = 0.5,
        skeleton_output: bool = False,
        skeleton: dict | None = None,
        ema_decay: float | None = None,
        ema_warmup: float = 10.0,
        mode_seeking_weight: float = 0.0,
        variety_weight: float = 0.0,
        variety_samples: int = 4,
        variety_window: int | None = None,
        discriminator_standardize: bool = False,
        discriminator_velocity: bool = False,
        pose_statistics: dict | None = None,
        discriminator_windows: list[int] | None = None,
        discriminator_window_weight: float = 1.0,
        discriminator_window_head: str = "lstm",
        mismatched_speech_weight: float = 0.0,
        mismatched_speech_shift: int = 0,
        feature_matching_weight: float = 0.0,
        r1_weight: float = 0.0,
        r1_lazy: bool = False,
        speech_context_frames: int = 1,
        lr_schedule: str = "constant",
        lr_schedule_iterations: int | None = None,
        figure_every: int = 1,
        validation_seed: int = 1234,
        validation_samples: int = 1,
    ):
        super().__init__(
            figure_every=figure_every, validation_seed=validation_seed, validation_samples=validation_samples
        )
        if unroll_style not in UNROLL_STYLES:
            raise ValueError(f"model.unroll_style must be one of {UNROLL_STYLES}, got {unroll_style!r}")
        if unroll_steps < 0:
            raise ValueError(f"model.unroll_steps must be >= 0, got {unroll_steps}")
        if skeleton_output and skeleton is None:
            raise ValueError("model.skeleton_output needs the data's skeleton statistics (skeleton=...)")
        if not mode_seeking_weight >= 0.0:
            raise ValueError(f"model.mode_seeking_weight must be >= 0, got {mode_seeking_weight}")
        if not variety_weight >= 0.0 or variety_samples < 1:
            raise ValueError(
                f"model.variety_weight must be >= 0 and variety_samples >= 1, got {variety_weight}, {variety_samples}"
            )
        if variety_window is not None and not variety_window >= 1:
            raise ValueError(f"model.variety_window must be null or >= 1 frame, got {variety_window}")
        if discriminator_standardize and pose_statistics is None:
            raise ValueError(
                "model.discriminator_standardize needs the data's pose statistics (pose_statistics=...)"
            )
        if discriminator_velocity and "velocity_std" not in (pose_statistics or {}):
            raise ValueError(
                "model.discriminator_velocity needs the data's pose statistics with their velocity_std "
                "(pose_statistics=...)"
            )
        if not discriminator_window_weight > 0.0:
            raise ValueError(
                f"model.discriminator_window_weight must be > 0, got {discriminator_window_weight}"
            )
        if discriminator_window_head not in WINDOW_HEADS:
            raise ValueError(
                f"model.discriminator_window_head must be one of {WINDOW_HEADS}, got {discriminator_window_head!r}"
            )
        if not mismatched_speech_weight >= 0.0:
            raise ValueError(f"model.mismatched_speech_weight must be >= 0, got {mismatched_speech_weight}")
        if not (isinstance(mismatched_speech_shift, int) and mismatched_speech_shift >= 0):
            raise ValueError(
                f"model.mismatched_speech_shift must be a whole number of frames >= 0, got {mismatched_speech_shift}"
            )
        if not feature_matching_weight >= 0.0:
            raise ValueError(f"model.feature_matching_weight must be >= 0, got {feature_matching_weight}")
        if not r1_weight >= 0.0:
            raise ValueError(f"model.r1_weight must be >= 0, got {r1_weight}")
        if r1_lazy and not r1_weight:
            raise ValueError("model.r1_lazy applies the R1 penalty lazily: it needs model.r1_weight > 0")
        if discriminator_windows and any(int(w) < 2 for w in discriminator_windows):
            raise ValueError(
                f"model.discriminator_windows must be window lengths of >= 2 frames, got {list(discriminator_windows)}"
            )
        if speech_context_frames < 1 or speech_context_frames % 2 == 0:
            raise ValueError(f"model.speech_context_frames must be odd and >= 1, got {speech_context_frames}")
        if lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"model.lr_schedule must be one of {LR_SCHEDULES}, got {lr_schedule!r}")
        if lr_schedule != "constant" and not (lr_schedule_iterations or 0) >= 1:
            raise ValueError(
                f"model.lr_schedule={lr_schedule} needs lr_schedule_iterations >= 1, got {lr_schedule_iterations}"
            )
        if ema_decay is not None and not 0.0 < ema_decay < 1.0:
            raise ValueError(f"model.ema_decay must be null or in (0, 1), got {ema_decay}")
        if not ema_warmup > 1.0:
            raise ValueError(f"model.ema_warmup must be > 1, got {ema_warmup}")
        if ema_warmup != 10.0 and not ema_decay:
            raise ValueError(
                f"model.ema_warmup={ema_warmup} shapes the moving average: it needs model.ema_decay"
            )
        betas = tuple(float(b) for b in betas)  # plain floats, so checkpoints load with weights_only=True
        # plain ints (a ListConfig would not load with weights_only=True); [] is the paper's frame D
        discriminator_windows = [int(w) for w in discriminator_windows] if discriminator_windows else None
        self.save_hyperparameters()
        self.automatic_optimization = False
        self.generator = Generator(
            speech_dim,
            noise_dim,
            pose_dim,
            embed_dim,
            hidden_size,
            num_layers,
            skeleton=skeleton if skeleton_output else None,
            speech_context_frames=speech_context_frames,
        )
        # The moving average of G's weights (a copy that no optimizer steps), and how many updates it has had.
        self.generator_ema = None
        if ema_decay:
            self.generator_ema = copy.deepcopy(self.generator).requires_grad_(False)
            self.register_buffer("ema_updates", torch.zeros((), dtype=torch.long))
        d_inputs = {
            "pose_dim": pose_dim,
            "speech_dim": speech_dim,
            "embed_dim": embed_dim,
            "hidden_size": hidden_size,
            "num_layers": num_layers,
            "pose_statistics": pose_statistics if discriminator_standardize else None,
            "velocity_std": pose_statistics["velocity_std"] if discriminator_velocity else None,
            "speech_context_frames": speech_context_frames,
        }
        self.discriminator = (
            WindowedDiscriminator(discriminator_windows, **d_inputs, window_head=discriminator_window_head)
            if discriminator_windows
            else Discriminator(**d_inputs)
        )
        self.steps_per_iteration = unroll_steps + 2
        self.batches_per_iteration = self.batches_per_iteration_of(
            {"unroll_steps": unroll_steps, "unroll_style": unroll_style}
        )

    def configure_optimizers(self):
        hp = self.hparams
        betas = tuple(hp.betas)
        opt_g = torch.optim.Adam(self.generator.parameters(), lr=hp.lr_generator, betas=betas)
        opt_d = torch.optim.Adam(self.discriminator.parameters(), lr=hp.lr_discriminator, betas=betas)
        return [opt_g, opt_d]

    def learning_rate_factor(self, iteration: int) -> float:
        """What both learning rates are multiplied by in `iteration` (0-based): 1 for "constant" (paper); for
        "cosine", 0.5 (1 + cos(pi n / N)) with N = `lr_schedule_iterations`, from 1 at the first iteration to 0
        at N (and 0 after it)."""
        hp = self.hparams
        if hp.lr_schedule == "constant":
            return 1.0
        progress = min(iteration, hp.lr_schedule_iterations) / hp.lr_schedule_iterations
        return 0.5 * (1.0 + math.cos(math.pi * progress))

    def _set_learning_rates(self, opt_g, opt_d) -> None:
        """Under a schedule, set each optimizer's rate for this iteration from the iteration count alone (a
        resumed run continues the schedule where it stopped, with no scheduler state to save), keeping the
        divergence guard's `lr_scale`; a constant rate is left as training started it."""
        if self.hparams.lr_schedule == "constant":
            return
        factor = self.learning_rate_factor(self.iteration)
        for optimizer in (opt_g, opt_d):
            for group in optimizer.optimizer.param_groups:
                group["lr"] = group["unscaled_lr"] * self.lr_scale * factor

    # -- generation -------------------------------------------------------------------------------------
    def noise_for(self, batch: dict, generator: torch.Generator | None = None, kind: str | None = None):
        hp = self.hparams
        kind = kind or hp.eval_noise
        if kind == "variating" and (hp.F is None or hp.p_repeat is None):
            raise ValueError(
                "variating noise needs Algorithm 2's noise.F and noise.p_repeat: this model's run used noise=repeat "
                "and records none (give them, e.g. noise.F=40 noise.p_repeat=0.5)"
            )
        return make_noise(
            kind,
            batch["lengths"],
            hp.noise_dim,
            hp.F,
            hp.p_repeat,
            generator=generator,
            max_len=batch["speech"].shape[1],
        )

    def validation_noise_for(self, batch: dict, generator: torch.Generator) -> torch.Tensor:
        """The training noise kind (`train_noise`), so that the checkpoint validation picks is the same for
        every `eval_noise`, F and p_repeat (store entries are shared across them)."""
        return self.noise_for(batch, generator, kind=self.hparams.train_noise)

    def generate(self, batch: dict, noise: torch.Tensor | None = None) -> torch.Tensor:
        """Scaled poses (B, T, pose_dim) for the batch's speech; noise of `eval_noise` kind drawn if None.
        Uses the moving average of G's weights where `ema_decay` is set."""
        if noise is None:
            noise = self.noise_for(batch)
        generator = self.generator_ema if self.generator_ema is not None else self.generator
        return generator(batch["speech"], noise.to(self.device), batch["lengths"])

    def _update_ema(self) -> None:
        if self.generator_ema is not None:
            update_moving_average(
                self.generator_ema,
                self.generator,
                self.hparams.ema_decay,
                self.ema_updates,
                warmup=self.hparams.ema_warmup,
            )

    # -- Algorithm 1 ------------------------------------------------------------------------------------
    def _fake(self, batch: dict, generator: torch.Generator | None = None) -> torch.Tensor:
        noise = self.noise_for(batch, generator, kind=self.hparams.train_noise).to(self.device)
        return self.generator(batch["speech"], noise, batch["lengths"])

    # -- what D says at each validation: a memorisation check ---------------------------------------------
    # val/d_real_train: D's mean output on the last training batch's real poses; val/d_real_dev on the dev
    # split's real poses; val/d_fake_dev on G's poses for the dev speech (training noise, drawn from a
    # generator of its own, so the training's random stream is untouched). A D that tells training sequences
    # from dev ones (d_real_train far above d_real_dev) has memorised the training set.
    def on_validation_epoch_start(self) -> None:
        super().on_validation_epoch_start()
        self._d_sums = {"val/d_real_dev": [0.0, 0], "val/d_fake_dev": [0.0, 0]}

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        super().validation_step(batch, batch_idx)
        generator = torch.Generator().manual_seed(self.validation_seed + 7919 + batch_idx)
        mask = length_mask(batch["lengths"], batch["motion"].shape[1])
        real, fake = torch.sigmoid(self._score_real_and_fake(batch, self._fake(batch, generator))).chunk(2)
        for key, scores in (("val/d_real_dev", real), ("val/d_fake_dev", fake)):
            self._d_sums[key][0] += float(scores[mask].sum())
            self._d_sums[key][1] += int(mask.sum())

    def on_validation_epoch_end(self) -> None:
        super().on_validation_epoch_end()
        if self.trainer.sanity_checking or not self._d_sums["val/d_real_dev"][1]:
            return
        logged = {key: total / count for key, (total, count) in self._d_sums.items()}
        probe = getattr(self, "_last_training_batch", None)
        if probe is not None:
            with torch.no_grad():
                logits = self.discriminator(probe["motion"], probe["speech"], probe["lengths"])
            mask = length_mask(probe["lengths"], probe["motion"].shape[1])
            logged["val/d_real_train"] = float(masked_mean(torch.sigmoid(logits), mask))
        self.log_scalars(logged, self.iteration)

    @staticmethod
    def _real_and_fake(batch: dict, fake: torch.Tensor) -> tuple:
        """D's inputs for the batch's real poses, then `fake`, as one batch of 2B sequences (one LSTM pass
        instead of two): poses (2B, T, pose_dim), speech (2B, T, speech_dim), lengths (2B,)."""
        return torch.cat([batch["motion"], fake]), batch["speech"].repeat(2, 1, 1), batch["lengths"].repeat(2)

    def _score_real_and_fake(self, batch: dict, fake: torch.Tensor) -> torch.Tensor:
        """D's frame logits (2B, T): the batch's real poses, then `fake` (`_real_and_fake`)."""
        return self.discriminator(*self._real_and_fake(batch, fake))

    def _discriminator_step(
        self, batch: dict, opt_d, fake: torch.Tensor | None = None, r1_weight: float = 0.0
    ) -> dict:
        """One D update, its loss with the R1 penalty at `r1_weight` (0: none); returns its losses, D(x) and
        D(G(z)) before it, and the fakes it used."""
        if fake is None:
            with torch.no_grad():
                fake = self._fake(batch)
        hp = self.hparams
        shift = hp.mismatched_speech_shift
        mismatched = hp.mismatched_speech_weight and (shift or len(batch["lengths"]) > 1)
        real_poses = batch["motion"]
        if r1_weight:  # the R1 penalty differentiates D's real logits with respect to these poses
            real_poses = real_poses.detach().requires_grad_(True)
        poses, speech, lengths = self._real_and_fake({**batch, "motion": real_poses}, fake)
        if mismatched:  # the real poses once more, on speech they do not answer: one pass of 3B
            if shift:
                wrong = shifted_pairs(batch["motion"], batch["speech"], batch["lengths"], shift)
            else:
                wrong = (batch["motion"], *mismatched_speech(batch["speech"], batch["lengths"]))
            poses, speech, lengths = (torch.cat([a, b]) for a, b in zip((poses, speech, lengths), wrong))
        parts = 3 if mismatched else 2
        scored = self.discriminator.scores(poses, speech, lengths)
        # per part (real, fake, then the mismatched pairs): [(logits, mask)] of each time scale
        by_part = [
            [(logits.chunk(parts)[i], mask.chunk(parts)[i]) for logits, mask in scored] for i in range(parts)
        ]
        real_scored, fake_scored = by_part[:2]
        loss_real = adversarial_loss(real_scored, real=True, window_weight=hp.discriminator_window_weight)
        loss_fake = adversarial_loss(fake_scored, real=False, window_weight=hp.discriminator_window_weight)
        stats = {}
        if mismatched:
            wrong_scored = by_part[2]
            loss_wrong = adversarial_loss(
                wrong_scored, real=False, window_weight=hp.discriminator_window_weight
            )
            weight = hp.mismatched_speech_weight
            loss_fake = (loss_fake + weight * loss_wrong) / (1.0 + weight)
            wrong_logits, wrong_mask = wrong_scored[0]
            stats["d_mismatched"] = masked_mean(torch.sigmoid(wrong_logits.detach()), wrong_mask)
        penalty = 0.0
        if r1_weight:
            r1 = r1_penalty(real_scored, real_poses)
            penalty = r1_weight / 2 * r1
            stats["r1"] = r1.detach()
        # the frames' scale gives the logged D(x) and D(G(z))
        real_logits, mask = real_scored[0]
        fake_logits = fake_scored[0][0]
        opt_d.zero_grad()
        self.manual_backward(loss_real + loss_fake + penalty)
        grad_norm = self.grad_norm(self.discriminator.parameters())
        self._clip(opt_d)
        opt_d.step()
        return {
            "d_loss_real": loss_real.detach(),
            "d_loss_fake": loss_fake.detach(),
            "d_real": masked_mean(torch.sigmoid(real_logits.detach()), mask),
            "d_fake": masked_mean(torch.sigmoid(fake_logits.detach()), mask),
            "grad_norm_d": grad_norm,
            "fake": fake,
            "mask": mask,
            **stats,
        }

    def _generator_step(self, batch: dict, opt_g) -> dict:
        hp = self.hparams
        mask = length_mask(batch["lengths"], batch["motion"].shape[1])
        # Samples per sequence's speech: the mode-seeking term needs 2, the variety term `variety_samples`.
        n_samples = max(2 if hp.mode_seeking_weight else 1, hp.variety_samples if hp.variety_weight else 1)
        many = {
            "speech": batch["speech"].repeat(n_samples, 1, 1),
            "lengths": batch["lengths"].repeat(n_samples),
        }
        noise = self.noise_for(many, kind=hp.train_noise).to(self.device)
        fakes = self.generator(many["speech"], noise, many["lengths"]).unflatten(0, (n_samples, -1))
        loss = adversarial_loss(
            self.discriminator.scores(fakes[0], batch["speech"], batch["lengths"]),
            real=True,
            window_weight=hp.discriminator_window_weight,
        )
        stats = {"g_loss": loss.detach()}
        if hp.feature_matching_weight:
            # Feature matching (Salimans et al. 2016): the generated frames' mean D features to the real ones'.
            with torch.no_grad():
                real_features = self.discriminator.features(
                    batch["motion"], batch["speech"], batch["lengths"]
                )
            fake_features = self.discriminator.features(fakes[0], batch["speech"], batch["lengths"])
            matching = feature_matching_distance(real_features, fake_features, mask)
            loss = loss + hp.feature_matching_weight * matching
            stats["feature_matching"] = matching.detach()
        if hp.mode_seeking_weight:
            # Mode seeking (Mao et al. 2019): distance between two fakes for the same speech per distance between
            # their noise; the loss 1 / (ratio + eps) pushes hardest where G ignores z and fades as samples spread.
            z = noise.unflatten(0, (n_samples, -1))
            ratio = masked_mean((fakes[0] - fakes[1]).abs(), mask) / (z[0] - z[1]).abs().mean()
            loss = loss + hp.mode_seeking_weight / (ratio + 1e-5)
            stats["mode_seeking_ratio"] = ratio.detach()
        if hp.variety_weight:
            # Variety loss (Gupta et al. 2018): the mean absolute error to the real motion of the closest of the
            # samples only, so G is taught the real motion without being pulled to the average of its modes.
            errors = (fakes - batch["motion"].unsqueeze(0)).abs().mean(-1)  # (n_samples, B, T)
            variety = closest_sample_error(errors, mask, hp.variety_window).mean()
            loss = loss + hp.variety_weight * variety
            stats["variety_error"] = variety.detach()
        opt_g.zero_grad()
        self.manual_backward(loss)
        grad_norm = self.grad_norm(self.generator.parameters())
        self._clip(opt_g)
        opt_g.step()
        self._update_ema()
        return {**stats, "grad_norm_g": grad_norm}

    def _clip(self, optimizer) -> None:
        if self.hparams.gradient_clip:
            self.clip_gradients(
                optimizer, gradient_clip_val=self.hparams.gradient_clip, gradient_clip_algorithm="norm"
            )

    def training_step(self, batch: dict, batch_idx: int) -> None:
        iteration = self.iteration + 1  # the one this step runs (its optimizer steps advance global_step)
        opt_g, opt_d = self.optimizers()
        self._set_learning_rates(opt_g, opt_d)
        batches = split_batch(batch, self.batches_per_iteration)
        first = batches[0]
        self._last_training_batch = {k: first[k].detach() for k in ("motion", "speech", "lengths")}
        unroll_steps = self.hparams.unroll_steps
        r1_weight = self.hparams.r1_weight
        if self.hparams.r1_lazy:  # once per iteration, for all of its 1 + k D steps
            r1_weight, unrolled_r1_weight = r1_weight * (1 + unroll_steps), 0.0
        else:
            unrolled_r1_weight = r1_weight
        stats = self._discriminator_step(first, opt_d, r1_weight=r1_weight)
        with torch.no_grad():
            after_real, after_fake = self._score_real_and_fake(first, stats["fake"]).chunk(2)

        style = self.hparams.unroll_style
        saved_parameters = saved_optimizer = None
        if unroll_steps:
            if (
                style in RESTORING_STYLES
            ):  # (the released code's backup aliases the live tensors: official keeps)
                saved_parameters = copy.deepcopy(self.discriminator.state_dict())
            if style == "paper":
                saved_optimizer = copy.deepcopy(opt_d.optimizer.state_dict())
            for step in range(1, unroll_steps + 1):
                if style in FRESH_BATCH_STYLES:
                    self._discriminator_step(batches[step], opt_d, r1_weight=unrolled_r1_weight)
                else:
                    self._discriminator_step(first, opt_d, fake=stats["fake"], r1_weight=unrolled_r1_weight)
        self.check_finite(d_loss_real=stats["d_loss_real"], d_loss_fake=stats["d_loss_fake"])
        g_stats = self._generator_step(first, opt_g)
        self.check_finite(g_loss=g_stats["g_loss"])
        if saved_parameters is not None:
            self.discriminator.load_state_dict(saved_parameters)
        if saved_optimizer is not None:
            opt_d.optimizer.load_state_dict(saved_optimizer)

        mask = stats["mask"]
        logged = {
            "train/d_loss_real": stats["d_loss_real"],
            "train/d_loss_fake": stats["d_loss_fake"],
            "train/g_loss": g_stats["g_loss"],
            "train/d_real": stats["d_real"],
            "train/d_fake": stats["d_fake"],
            "train/d_real_after": masked_mean(torch.sigmoid(after_real), mask),
            "train/d_fake_after": masked_mean(torch.sigmoid(after_fake), mask),
            "train/grad_norm_d": stats["grad_norm_d"],
            "train/grad_norm_g": g_stats["grad_norm_g"],
        }
        if "d_mismatched" in stats:  # D(x) with another sequence's speech (mismatched_speech_weight)
            logged["train/d_mismatched"] = stats["d_mismatched"]
        if "r1" in stats:  # the squared gradient of D's real logits per real frame (r1_weight)
            logged["train/r1"] = stats["r1"]
        for key in ("mode_seeking_ratio", "variety_error", "feature_matching"):
            if key in g_stats:
                logged[f"train/{key}"] = g_stats[key]
        # epoch means for the run's verdict (training.final_train_stats reads train/*_epoch); TensorBoard gets
        # each iteration's values
        epoch_means = {f"{name}_epoch": value for name, value in logged.items()}
        self.log_dict(
            epoch_means, on_step=False, on_epoch=True, logger=False, batch_size=len(first["lengths"])
        )
        self.log_scalars(logged, iteration, every=self.trainer.log_every_n_steps)
