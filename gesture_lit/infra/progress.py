"""The training progress bar: one bar over the run's iterations of Algorithm 1, with the latest dev KDE.

Lightning's own bar restarts at every epoch ("Epoch 3: 100/100"), and an epoch here is only the stretch between
two dev evaluations (`trainer.val_check_interval` iterations), so it never said how far the run was. This bar
counts iterations of the run, `trainer.max_steps` of them (a resumed run starts where its checkpoint left off),
and shows the last dev KDE log-likelihood (`val_kde`, which the models log for it) beside the rate and the
time left. `train.py` installs it where `trainer.enable_progress_bar` is on (`training.build_trainer`).
"""

from __future__ import annotations

import math
from typing import Any

from lightning.pytorch.callbacks import TQDMProgressBar


class IterationProgressBar(TQDMProgressBar):
    """`iteration 120/300 [02:41<04:03, 0.74it/s, dev KDE=-88.4]`; `iterations`: the run's total."""

    DESCRIPTION = "iteration"

    def __init__(self, iterations: int, refresh_rate: int = 1):
        super().__init__(refresh_rate=refresh_rate, leave=False)
        self.iterations = int(iterations)

    def on_train_start(self, trainer, pl_module) -> None:
        bar = self.init_train_tqdm()
        bar.reset(total=self.iterations)
        bar.set_description(self.DESCRIPTION)
        bar.n = self._iteration(pl_module)  # a resumed run goes on from its checkpoint's iteration
        bar.refresh()
        self.train_progress_bar = bar

    def on_train_epoch_start(self, trainer, *_: Any) -> None:
        pass  # one bar for the whole run: an epoch is only the stretch between dev evaluations

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx: int) -> None:
        iteration = self._iteration(pl_module)
        bar = self.train_progress_bar
        if bar is not None and self._should_update(iteration, bar.total):
            bar.n = iteration
            bar.set_postfix(self.get_metrics(trainer, pl_module), refresh=False)
            bar.refresh()

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        if not self.train_progress_bar.disable:
            self.train_progress_bar.set_postfix(self.get_metrics(trainer, pl_module))

    def get_metrics(self, trainer, pl_module) -> dict:
        """The latest dev KDE only (no version number, no other logged values)."""
        value = trainer.progress_bar_metrics.get("val_kde")
        if value is None or not math.isfinite(float(value)):
            return {}
        return {"dev KDE": f"{float(value):.4g}"}

    @staticmethod
    def _iteration(pl_module) -> int:
        return int(getattr(pl_module, "iteration", pl_module.global_step))
