"""A gesture model from outside the package, to prove that a new model is one module plus one config
(tests/toy_conf/model/toy.yaml); tests/test_registry.py trains, evaluates and tables it.

A deterministic per-frame linear map from the six prosodic features to the pose, trained by mean squared error:
no noise, no context, nothing to learn from but the registry's plumbing.
"""

import torch
from torch import nn

from gesture_lit.data.batches import length_mask
from gesture_lit.models.base import GestureModule


class ToyModule(GestureModule):
    """pose (B, T, pose_dim) = W speech (B, T, speech_dim) + b, scaled units."""

    is_generative = False
    row = "Toy (per-frame linear)"

    def __init__(self, speech_dim: int, pose_dim: int, lr: float = 1e-2, figure_every: int = 0):
        super().__init__(figure_every=figure_every)
        self.save_hyperparameters()
        self.linear = nn.Linear(speech_dim, pose_dim)

    def generate(self, batch: dict, noise: torch.Tensor | None = None) -> torch.Tensor:
        return self.linear(batch["speech"])

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        mask = length_mask(batch["lengths"], batch["speech"].shape[1])
        loss = ((self.generate(batch) - batch["motion"]) ** 2)[mask].mean()
        self.check_finite(loss=loss)
        return loss

    def configure_optimizers(self):
        return torch.optim.Adam(self.parameters(), lr=self.hparams.lr)
