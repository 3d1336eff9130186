"""Figures for TensorBoard and reports (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def wrist_height_figure(
    generated: np.ndarray, real: np.ndarray, joints: Sequence[str], fps: float, up_axis: int = 1
):
    """Height of both wrists over time, generated (solid) against real (dashed).

    generated, real: (T, 3 * len(joints)) poses in file units; the wrists are the joints named LeftHand and
    RightHand; `up_axis` is the vertical coordinate (1 = y, BVH's usual up).
    """
    figure, axis = plt.subplots(figsize=(7, 3))
    time = np.arange(len(real)) / fps
    for name, colour in (("LeftHand", "tab:blue"), ("RightHand", "tab:red")):
        if name not in joints:
            continue
        column = 3 * list(joints).index(name) + up_axis
        axis.plot(time, generated[:, column], color=colour, label=f"{name} generated")
        axis.plot(time, real[:, column], color=colour, linestyle="--", alpha=0.6, label=f"{name} real")
    axis.set_xlabel("time (s)")
    axis.set_ylabel("height (file units)")
    axis.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    return figure
