"""`python -m gesture_lit.commands.curves 'runs=[<run folder>,...]' out=<file.png> [discriminator=true]`: learning
curves, or what D says at each validation, from runs' TensorBoard logs (`gesture_lit.workflows.curves`). A Hydra
app on conf/curves.yaml (`--help`); exit status 0, 2 where a run folder has no logs (`gesture_lit.commands.runner`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.workflows.curves import (
    discriminator_figure,
    learning_curve_figure,
    read_scalars,
    run_label,
)


class CurvesError(ValueError):
    """Bad input to the curves command: no run folder given, or one without TensorBoard logs."""


def curves_command(cfg) -> list[Path]:
    """Read every run's scalars, plot them (conf/curves.yaml), write the PNG; print each run's best dev KDE.
    Returns the written PNG."""
    if OmegaConf.is_missing(cfg, "runs"):
        raise CurvesError("runs=<run folder or [folders]> is required")
    runs = cfg.runs if OmegaConf.is_list(cfg.runs) else [cfg.runs]
    if not runs:
        raise CurvesError("runs=[] names no run folder")
    curves = {}
    try:
        for run in map(Path, map(str, runs)):
            label = run_label(run)
            curves[f"{label} ({run.name})" if label in curves else label] = read_scalars(run)
    except FileNotFoundError as error:
        raise CurvesError(str(error)) from None
    figure = discriminator_figure(curves) if cfg.discriminator else learning_curve_figure(curves)
    out = Path(str(cfg.out))
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    for label, scalars in curves.items():
        kde = scalars.get("val/kde")
        if kde is not None and len(kde[1]):
            best = int(np.argmax(kde[1]))
            print(
                f"{label}: best dev KDE {kde[1][best]:.1f} at iteration {kde[0][best]}, last {kde[1][-1]:.1f}",
                file=sys.stderr,
            )
    return [out]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status: 0 when the figure was written, 2 when a run folder has no
    logs (see `gesture_lit.commands.runner`)."""
    app = command_app("curves", curves_command, (CurvesError,), 2, "no figure written")
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
