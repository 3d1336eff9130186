"""Run folder names made from Hydra's override string: one path component, bounded in length.

`conf/hydra/default.yaml` names run and sweep-job folders `${safe_dirname:${hydra.job.override_dirname}}`.
Raw override values would otherwise become path components: `task_name=../../../x` climbs out of `outputs/`,
an absolute path value nests folders, and a long override list exceeds the filesystem's 255-byte name limit.
"""

from __future__ import annotations

import hashlib
import re
import sys
from pathlib import Path

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from gesture_lit.infra.launchers import slurm_gpus

# Characters (after the time prefix, e.g. 16 for "12-00-00-000000_") a run folder's override part may
# have: well under the 255-byte name limit of common filesystems, leaving room for the full path.
MAX_NAME_CHARACTERS = 120
HASH_CHARACTERS = 8
_UNSAFE = re.compile(r"[^A-Za-z0-9._,=+@-]")


def safe_dirname(text: object, max_characters: int = MAX_NAME_CHARACTERS) -> str:
    """`text` (e.g. "model=baseline,seed=3") as one folder name of at most `max_characters` ASCII characters.

    Every character other than letters, digits and `. _ , = + @ -` becomes `_` (path separators included, so
    the name is one path component and never `.` or `..`). A name that had to change, or is longer than
    `max_characters`, is cut and ends in `-` and the first 8 hex digits of the SHA-256 of the full text, so
    different override strings keep different names. Text that is already safe and short is kept as it is.
    """
    text = "" if text is None else str(text)
    name = _UNSAFE.sub("_", text)
    if name in (".", ".."):
        name = "_" * len(name)
    if name == text and len(name) <= max_characters:
        return name
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:HASH_CHARACTERS]
    return f"{name[: max_characters - HASH_CHARACTERS - 1]}-{digest}"


def register_resolvers() -> None:
    """Make `${safe_dirname:...}` and the cluster launcher's `${slurm_gpus:...}` (`gesture_lit.infra.launchers`)
    available to configs (idempotent; train.py calls it before Hydra starts)."""

    OmegaConf.register_new_resolver("safe_dirname", safe_dirname, replace=True)
    OmegaConf.register_new_resolver("slurm_gpus", slurm_gpus, replace=True)


class OutputFolderCheck(Callback):
    """A Hydra callback (`callbacks` of conf/hydra/default.yaml and command.yaml): before Hydra makes the run's
    or the sweep's folder, one below a regular file (`paths.log_dir=<a file>`) is refused in one line, exit
    status 2, instead of Hydra's traceback of its mkdir."""

    def on_run_start(self, config: DictConfig, **kwargs) -> None:
        check_output_folder(config, config.hydra.run.dir)

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        check_output_folder(config, config.hydra.sweep.dir)


def check_output_folder(config: DictConfig, folder: object) -> None:
    """SystemExit(2), after one line naming paths.log_dir, where the nearest existing ancestor of `folder`
    (itself included) is not a folder."""
    path = Path(str(folder)).absolute()
    existing = next(parent for parent in (path, *path.parents) if parent.exists())
    if not existing.is_dir():
        where = OmegaConf.select(config, "paths.log_dir")
        print(
            f"{config.hydra.job.name}: paths.log_dir={where}: {existing} is a file, not a folder",
            file=sys.stderr,
        )
        raise SystemExit(2)


register_resolvers()
