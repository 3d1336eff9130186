"""What every gesture model shares: iteration accounting, dev-set validation and its TensorBoard output.

A subclass implements `generate(batch, noise=None)` (scaled poses, (B, T, D)) and `training_step`. Validation
generates the dev split with fixed noise and logs, in original units (the data module's scaler inverts):
- `val/kde`: the paper's KDE log-likelihood of the real dev frames under the generated ones, the mean over
  `validation_samples` generations of the split (1: one seed), each from fixed noise;
- `val/mse`: mean squared error against the real poses (file units squared);
- `val/noise_spread`: mean distance between two generations of the same utterance with different noise
  (0 for a deterministic model), in file units per value;
- `val/bone_error_mean`, `val/bone_error_p95`: per-link length error against the training data's links
  (`gesture_lit.data.skeleton.bone_length_error`), file units;
- `val/fgd`, `val/fgd_raw`, `val/bc`, `val/timing`: FGD (extractor features and raw windows), beat
  consistency and the timing score against its shift null (`gesture_lit.eval.standard`), where the training script gave the model a prepared `gesture_metrics`
  (cheap: the extractor is trained once before training and cached);
- a figure of one dev utterance's wrist heights, generated against real, every `figure_every` validations.

Iterations: under manual optimization Lightning's `global_step` counts every optimizer step, so a model
declares `steps_per_iteration` and the training script converts an iteration budget into trainer steps.

Where a new model goes: one module with a subclass of `GestureModule` (its networks, losses, `training_step`,
`generate`, `noise_for` if it takes noise, and its Table 1 row: `row`, or `table_row` where the arguments name
it; `speech_dim` and `pose_dim` arrive from the data, `gesture_lit.workflows.training.build_model`), and one config
`conf/model/<name>.yaml` naming the class (`_target_`) with its arguments. Defining the subclass registers it
in `MODEL_CLASSES`, the allow-list of classes a checkpoint may name (`gesture_lit.workflows.checkpoint`); nothing else is
edited. The package's own models live in `gesture_lit/models/` and are imported (so registered) by
`gesture_lit.workflows.checkpoint`; tests/toy_model.py is a model from outside the package, trained, evaluated and
tabled by tests/test_registry.py.

Where a new metric goes: a measure of the test split into `gesture_lit.eval.evaluate.score_samples` (or the
motion measures it calls, `motion_measures`), which scores every model and every reference row alike; a
dev-set measure into `validation_step` / `on_validation_epoch_end` here (distances between samples come
from `gesture_lit.eval.evaluate.sample_distances`, shared by both); its Table 1 column is one entry of
`gesture_lit.eval.measures.MEASURES`.
"""

from __future__ import annotations

import lightning as L
import torch

from gesture_lit.data.batches import length_mask
from gesture_lit.data.skeleton import bone_length_error, joint_roles
from gesture_lit.eval.evaluate import sample_distances, speech_energies, speech_pitches
from gesture_lit.eval.kde import kde_log_likelihood
from gesture_lit.eval.plots import wrist_height_figure


@torch.no_grad()
def update_moving_average(
    average: torch.nn.Module, current: torch.nn.Module, decay: float, updates, warmup: float = 10.0
) -> None:
    """One update of `average`'s weights towards `current`'s: average <- rate average + (1 - rate) current, with
    the warm-up rate = min(decay, (1 + n) / (warmup + n)) after n updates, so that until `decay` caps it the
    average spans about the last (warmup + n) / (warmup - 1) updates (warmup 2: all of them, equally weighted);
    `updates` (a 0-d integer buffer of the model, n) is incremented in place."""
    n = int(updates)
    rate = min(decay, (1 + n) / (warmup + n))
    for mean, value in zip(average.parameters(), current.parameters()):
        mean.lerp_(value, 1.0 - rate)
    updates += 1


class TrainingDiverged(RuntimeError):
    """A loss or parameter became NaN or infinite."""


# Every subclass of GestureModule, by its import path ("gesture_lit.models.gan.GanModule", the `_target_` of its
# config): the allow-list of classes a checkpoint may name. A class enters it by being defined.
MODEL_CLASSES: dict[str, type[GestureModule]] = {}


class GestureModule(L.LightningModule):
    """Base class; see the module docstring."""

    is_generative: bool = True
    steps_per_iteration: int = 1
    # The Table 1 row this model scores (`table_row`); None: the class name.
    row: str | None = None

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        MODEL_CLASSES[f"{cls.__module__}.{cls.__qualname__}"] = cls

    @classmethod
    def table_row(cls, hparams) -> str:
        """The Table 1 row of the model built with the arguments `hparams` (its config's `model` section, a
        mapping): `row`, else the class name. A model whose arguments change its row overrides this."""
        return cls.row or cls.__name__

    @classmethod
    def data_arguments(cls, hparams, data) -> dict:
        """The constructor arguments the model built with `hparams` (its config's `model` section) takes from
        the data, `data` being the set-up `GestureDataModule` (`gesture_lit.workflows.training.build_model`
        passes them beside the config's): the sizes of its speech input and of a pose, and, for a model with
        `skeleton_output` (the skeleton-keeping output layer, `networks.SkeletonPose`), the skeleton statistics
        it is built from. A model that needs more of the data (pose statistics, another speech feature)
        extends this."""
        arguments = {"speech_dim": data.speech_dim, "pose_dim": data.pose_dim}
        if hparams.get("skeleton_output"):
            arguments["skeleton"] = data.skeleton_statistics()
        return arguments

    @classmethod
    def batches_per_iteration_of(cls, hparams) -> int:
        """How many independent random training batches one iteration of the model built with `hparams` (its
        config's `model` section) draws: the data module's `batches_per_iteration`, set from this before the
        model is built (`gesture_lit.workflows.training.build_datamodule`). 1 unless a model overrides it."""
        return 1

    def __init__(self, figure_every: int = 1, validation_seed: int = 1234, validation_samples: int = 1):
        super().__init__()
        if int(validation_samples) < 1:
            raise ValueError(f"model.validation_samples must be >= 1, got {validation_samples}")
        self.figure_every = figure_every
        self.validation_seed = validation_seed
        self.validation_samples = int(validation_samples)
        self._val_outputs: list[dict] = []
        self._validations = 0
        # A prepared `gesture_lit.eval.standard.GestureMetrics` (set by the training script), or None.
        self.gesture_metrics = None

    @property
    def iteration(self) -> int:
        """Training iterations completed (Algorithm 1 iterations, not optimizer steps)."""
        return self.trainer.global_step // self.steps_per_iteration if self._trainer is not None else 0

    def generate(self, batch: dict, noise: torch.Tensor | None = None) -> torch.Tensor:
        raise NotImplementedError

    def noise_for(self, batch: dict, generator: torch.Generator | None = None) -> torch.Tensor | None:
        """Noise of the kind this model generates with at evaluation time; None for deterministic models."""
        return None

    def validation_generate(self, batch: dict, noise: torch.Tensor | None) -> torch.Tensor:
        """Generation for dev validation; like `validation_noise_for` it must not depend on how the model is
        evaluated afterwards (a model whose generation has its own evaluation settings overrides it).
        Default: `generate`."""
        return self.generate(batch, noise)

    def validation_noise_for(self, batch: dict, generator: torch.Generator) -> torch.Tensor | None:
        """Noise for dev validation. It must depend only on what is trained (not on how the model is evaluated
        afterwards): the best checkpoint is chosen by validation, and runs that differ only in evaluation
        settings share one trained model (`gesture_lit.workflows.store`). Default: `noise_for`."""
        return self.noise_for(batch, generator)

    # -- validation ---------------------------------------------------------------------------------------
    def on_validation_epoch_start(self) -> None:
        self._val_outputs = []

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        generator = torch.Generator().manual_seed(self.validation_seed + batch_idx)
        first = self.validation_generate(batch, self.validation_noise_for(batch, generator))
        second = (
            self.validation_generate(batch, self.validation_noise_for(batch, generator))
            if self.is_generative
            else first
        )
        # the further generations val/kde averages (after the two above, so they leave them as they were)
        more = [
            self.validation_generate(batch, self.validation_noise_for(batch, generator)).detach().cpu()
            for _ in range(self.validation_samples - 2 if self.is_generative else 0)
        ]
        self._val_outputs.append(
            {
                "generated": first.detach().cpu(),
                "second": second.detach().cpu(),
                "more": more,
                "real": batch["motion"].detach().cpu(),
                "lengths": batch["lengths"].cpu(),
            }
        )

    def on_validation_epoch_end(self) -> None:
        if not self._val_outputs or self.trainer.sanity_checking:
            return
        # Original units where the data module can invert its scaling; scaled units otherwise.
        datamodule = self.trainer.datamodule
        unscale = getattr(datamodule, "unscale_motion", lambda x: x)
        generated, second, more, real = [], [], [], []
        for out in self._val_outputs:
            mask = length_mask(out["lengths"], out["real"].shape[1])
            generated.append(out["generated"][mask])
            second.append(out["second"][mask])
            more.append([sample[mask] for sample in out["more"]])
            real.append(out["real"][mask])
        generated = unscale(torch.cat(generated).double()).numpy()
        second = unscale(torch.cat(second).double()).numpy()
        more = [unscale(torch.cat(sample).double()).numpy() for sample in zip(*more)]
        real = unscale(torch.cat(real).double()).numpy()
        n_sequences = sum(len(out["lengths"]) for out in self._val_outputs)
        bones = {}
        if hasattr(datamodule, "reference_link_lengths"):
            error = bone_length_error([generated], datamodule.parents, datamodule.reference_link_lengths())
            bones = {"val/bone_error_mean": error["mean"], "val/bone_error_p95": error["p95"]}
        score = kde_log_likelihood(generated, real, n_sequences=n_sequences)
        # val/kde: the mean over validation_samples generations (a deterministic model has one)
        others = [second, *more][: self.validation_samples - 1] if self.is_generative else []
        scores = [float(score.mean)] + [
            float(kde_log_likelihood(g, real, n_sequences=n_sequences).mean) for g in others
        ]
        kde = sum(scores) / len(scores)
        distances = sample_distances([generated], real, second=second)
        metrics = {
            "val/kde": kde,
            "val/kde_bandwidth": float(score.bandwidth),
            "val/mse": distances["mse"],
            "val/noise_spread": distances["noise_spread"],
            "val/real_spread": distances["real_spread"],
            **bones,
        }
        metrics.update(self._standard_metrics(datamodule, unscale))
        # for the checkpoint callbacks (val/kde) and metrics.json's dev_last; TensorBoard gets them by iteration
        self.log_dict(metrics, prog_bar=False, logger=False)
        self.log("val_kde", metrics["val/kde"], prog_bar=True, logger=False)
        self.log_scalars(metrics, self.iteration)
        if self.figure_every and datamodule is not None and self._validations % self.figure_every == 0:
            self._log_figure(self._val_outputs[0], datamodule)
        self._validations += 1

    def _standard_metrics(self, datamodule, unscale) -> dict[str, float]:
        """val/fgd, val/fgd_raw, val/bc, val/timing of the first generation against the real dev motions (per sequence,
        in file units), or {} without a prepared `gesture_metrics` or the dev features."""
        gesture_metrics = getattr(self, "gesture_metrics", None)
        features = getattr(datamodule, "features", {}).get("dev")
        if gesture_metrics is None or not gesture_metrics.ready or not features:
            return {}
        generated, real = [], []
        for out in self._val_outputs:
            for k, length in enumerate(out["lengths"].tolist()):
                generated.append(unscale(out["generated"][k, :length].double()).numpy())
                real.append(unscale(out["real"][k, :length].double()).numpy())
        if len(real) != len(features):  # not the dev split in file order: nothing to pair the speech with
            return {}
        try:
            scores = gesture_metrics.score(
                {0: generated}, real, speech_energies(features), None, speech_pitches(features)
            )
        except ValueError:  # e.g. dev utterances shorter than one FGD window
            return {}
        keys = ("fgd", "fgd_raw", "bc", "timing")
        return {f"val/{key}": float(scores[key]) for key in keys if key in scores}

    def _log_figure(self, out: dict, datamodule) -> None:
        experiment = getattr(self.logger, "experiment", None)
        if experiment is None or not hasattr(experiment, "add_figure"):
            return

        length = int(out["lengths"][0])
        generated = datamodule.unscale_motion(out["generated"][0, :length].double()).numpy()
        real = datamodule.unscale_motion(out["real"][0, :length].double()).numpy()
        joints = joint_roles(datamodule.settings.joints)  # the paper's names: the wrists by role
        figure = wrist_height_figure(generated, real, joints, datamodule.settings.fps)
        experiment.add_figure("dev/wrist_height", figure, global_step=self.iteration)

    # -- helpers for subclasses -------------------------------------------------------------------------
    def log_scalars(self, values: dict, iteration: int, every: int = 1) -> None:
        """Write each of `values` (name -> number or 0-d tensor) to the run's TensorBoard at step `iteration`,
        an iteration of Algorithm 1 (1 = the first; a validation after iteration i at i), where `iteration`
        is a multiple of `every` (trainer.log_every_n_steps for the training scalars).

        Lightning's own logging (`self.log`) would put them at its batch count, add an `epoch` scalar to every
        write and, with on_epoch, `_step` / `_epoch` copies of each; the models call `self.log(...,
        logger=False)` only for what the callbacks and the progress bar read."""
        if every > 1 and iteration % every:
            return
        for logger in self.loggers:
            experiment = getattr(logger, "experiment", None)
            if not hasattr(experiment, "add_scalar"):
                continue
            for name, value in values.items():
                experiment.add_scalar(name, float(value), global_step=iteration)

    def check_finite(self, **losses: torch.Tensor) -> None:
        """Stop with a clear message naming the iteration when a loss is NaN or infinite."""
        bad = [name for name, value in losses.items() if not torch.isfinite(value).all()]
        if bad:
            raise TrainingDiverged(
                f"training diverged at iteration {self.iteration}: non-finite {', '.join(bad)}"
            )

    def on_save_checkpoint(self, checkpoint: dict) -> None:
        # The global torch RNG draws every noise vector of training: with it a resumed run continues the
        # same random stream as an uninterrupted one (the batch sampler is seeded by epoch).
        checkpoint["torch_rng_state"] = torch.get_rng_state()

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        if "torch_rng_state" in checkpoint:
            self._rng_state_to_restore = checkpoint["torch_rng_state"]

    # Learning rates are multiplied by this when training starts (the divergence guard's rollback lowers it).
    lr_scale: float = 1.0

    def on_train_start(self) -> None:
        for optimizer in self.trainer.optimizers:
            for group in optimizer.param_groups:
                group.setdefault("unscaled_lr", group["lr"])
                group["lr"] = group["unscaled_lr"] * self.lr_scale
        state = getattr(self, "_rng_state_to_restore", None)
        if state is not None:
            torch.set_rng_state(state)
            self._rng_state_to_restore = None

    @staticmethod
    def grad_norm(parameters) -> float:
        norms = [p.grad.detach().norm() for p in parameters if p.grad is not None]
        return float(torch.linalg.vector_norm(torch.stack(norms))) if norms else 0.0
