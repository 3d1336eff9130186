"""The model shipped inside the package: `python generate.py audio=<wav>` uses it when no run is found.

    default.ckpt   the default preset's generator (`write_generation_checkpoint`: no discriminator, no
                   optimizer states), with its scalers, feature settings and skeleton, so generation needs
                   neither the training corpus nor a run folder
    default.json   its test metrics and the exact command that trained it

`python -m gesture_lit.commands.pretrained run=<run folder>` replaces both (`gesture_lit.workflows.ship`).
"""

from pathlib import Path

SHIPPED_CHECKPOINT = Path(__file__).with_name("default.ckpt")
SHIPPED_FACTS = Path(__file__).with_name("default.json")
