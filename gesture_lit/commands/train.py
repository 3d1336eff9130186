"""`python train.py [group=option ...] [key=value ...]`: train a gesture model, evaluate it and write the run's
metrics.json (`gesture_lit.workflows.training.train`; the settings: conf/train.yaml, `--help`).

A Hydra app through the one runner (`gesture_lit.commands.runner`): the path of metrics.json on stdout; bad
input (a file, a config key or value, a folder that cannot be written) is one line and exit status 2, the run
folder marked failed (metrics.json with the error, the traceback in error.txt); a bug is raised with its
traceback, its run folder marked failed too. In a sweep (`-m`) one failing job, whatever failed, is recorded in
its own folder and the sweep goes on (exit status 2 or 1 at the end). SIGTERM is left to the process (a
launcher's requeue); a killed run continues from its last checkpoint when the same command runs again
(the trained-model store, `gesture_lit.workflows.store`).
"""

from __future__ import annotations

import errno
import logging
import sys
from pathlib import Path

from hydra.errors import InstantiationException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from gesture_lit.commands.runner import command_app, run_app

# OSError numbers that say what is wrong with where the run writes, not a bug: a full disk, a file-size limit
# (ulimit -f), a quota, a read-only or forbidden folder, a path through a file.
WHERE_IT_WRITES = {
    errno.ENOSPC,
    errno.EFBIG,
    errno.EDQUOT,
    errno.EROFS,
    errno.EACCES,
    errno.EPERM,
    errno.ENOTDIR,
    errno.EISDIR,
}


class RunFailed(ValueError):
    """A run that stopped on bad input; the message says what, and where the failure is recorded."""


def underlying(error: BaseException) -> BaseException:
    """The error itself, or, for one raised inside Hydra's instantiate, its cause."""
    if isinstance(error, InstantiationException) and error.__cause__ is not None:
        return error.__cause__
    return error


def is_bad_input(error: BaseException) -> bool:
    """Errors that report bad input (a file, a config key or value) in their message, not a bug: ValueError
    (the data, config and checkpoint checks raise it or a subclass), a missing file, an OmegaConf error, a
    folder that cannot be written (`WHERE_IT_WRITES`: a full disk, ...), or any of these raised inside Hydra's
    instantiate."""
    bad = (ValueError, FileNotFoundError, NotADirectoryError, OmegaConfBaseException)
    cause = underlying(error)
    return isinstance(cause, bad) or (isinstance(cause, OSError) and cause.errno in WHERE_IT_WRITES)


def one_line(error: BaseException) -> str:
    """`Type: message` of the error (of its cause, for one raised inside instantiate) on one line."""
    error = underlying(error)
    return " ".join(f"{type(error).__name__}: {error}".split())


def train_job(cfg: DictConfig) -> list[Path]:
    """One training run (a sweep runs one per combination); returns [its metrics.json]."""
    # Imported here, not at the top: torch and Lightning take seconds to import, which `--help`, `--cfg` and a
    # config Hydra refuses should not wait for (1 s instead of 8 on this project's machine).
    from gesture_lit.workflows.training import record_failure, train

    # Lightning, imported before Hydra set up logging, installed its own console handler and stopped its
    # records from propagating; let them go through Hydra's handlers (console + the run's train.log) instead.
    for name in ("lightning", "lightning.pytorch", "lightning.fabric"):
        logging.getLogger(name).handlers.clear()
        logging.getLogger(name).propagate = True
    output_dir = Path(cfg.paths.output_dir)
    try:
        train(cfg)
    except Exception as error:
        record_failure(output_dir, error)
        if is_bad_input(error):
            raise RunFailed(
                f"{one_line(error)} (run folder {output_dir}: failed, traceback in error.txt)"
            ) from error
        raise
    return [output_dir / "metrics.json"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status (see the module docstring)."""
    app = command_app(
        "train", train_job, (RunFailed,), 2, "the run stopped", sweep_survives_errors=True, sigterm=False
    )
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
