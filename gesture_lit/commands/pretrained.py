"""`python -m gesture_lit.commands.pretrained run=<run folder> [which=last|best]`: ship a finished run's model
inside the package (gesture_lit/pretrained/default.ckpt and default.json; `gesture_lit.workflows.ship`), a
maintainer's step before committing both files. `which`: the checkpoint, default the one the run evaluated.

A Hydra app on conf/pretrained.yaml (`--help`; exit status as `gesture_lit.commands.runner`'s: 2 for a run that
cannot be shipped).
"""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import OmegaConf

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.workflows.ship import ship


class ShipError(ValueError):
    """A run that cannot be shipped: not finished, not ok, no checkpoint; the message names it."""


def ship_command(cfg) -> list[Path]:
    """`ship` the run `cfg.run` (conf/pretrained.yaml); returns the two files written."""
    if OmegaConf.is_missing(cfg, "run"):
        raise ShipError("run=<finished run folder> is required")
    if cfg.which not in (None, "last", "best"):
        raise ShipError(f"which must be last, best or null, got {cfg.which!r}")
    try:
        return list(ship(Path(str(cfg.run)), cfg.which))
    except (OSError, ValueError) as error:
        raise ShipError(str(error)) from None


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status (see `gesture_lit.commands.runner`)."""
    app = command_app("pretrained", ship_command, (ShipError,), 2, "nothing shipped")
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
