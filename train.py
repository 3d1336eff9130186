"""Train a gesture model: `python train.py [group=option ...] [key=value ...]` (see conf/train.yaml).

Examples:
    python train.py                                   # unrolled CGAN on the embedded corpus, quick preset
    python train.py model=baseline seed=3
    python train.py -m noise.F=20,30,40,50,60
    python train.py data=takeuchi data.corpus.root=/data/takeuchi experiment=paper
"""

import errno
import logging
import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from gesture_lit import naming

os.environ.setdefault("GESTURE_LIT_ROOT", str(Path(__file__).resolve().parent))


@hydra.main(version_base="1.3", config_path="conf", config_name="train")
def main(cfg: DictConfig) -> float:
    from gesture_lit.training import record_failure, train

    # Hydra names the run folder with ${safe_dirname:...}: registered when this module is imported, and
    # again here, since a launcher's worker process unpickles main (which imports `naming`) without it.
    naming.register_resolvers()

    # Lightning installs its own console handlers; let its records go through Hydra's (console + run log)
    # once instead of twice.
    for name in ("lightning", "lightning.pytorch", "lightning.fabric"):
        logging.getLogger(name).handlers.clear()
    try:
        metrics = train(cfg)
    except Exception as error:
        if HydraConfig.get().mode != RunMode.MULTIRUN:
            if not is_bad_input(error):
                raise  # a bug: the whole traceback
            # Bad input (a file, a key, a value): the message in one line; the run folder says it failed.
            record_failure(Path(cfg.paths.output_dir), error)
            logging.getLogger(__name__).error(
                "%s (run folder %s: failed, traceback in error.txt)", one_line(error), cfg.paths.output_dir
            )
            sys.exit(2)
        # In a sweep, one failing job must neither stop the others nor vanish: record it and go on.
        record_failure(Path(cfg.paths.output_dir), error)
        logging.getLogger(__name__).exception("job failed; recorded in metrics.json, the sweep goes on")
        return float("nan")
    return metrics.get("test", {}).get("kde_mean", float("nan"))


def underlying(error: BaseException) -> BaseException:
    """The error itself, or, for one raised inside Hydra's instantiate, its cause."""
    from hydra.errors import InstantiationException

    if isinstance(error, InstantiationException) and error.__cause__ is not None:
        return error.__cause__
    return error


def is_bad_input(error: BaseException) -> bool:
    """Errors that report bad input (a file, a config key or value) in their message, not a bug: ValueError
    (the data, config and checkpoint checks raise it or a subclass), a missing file, an OmegaConf error, a
    folder that cannot be written (`WHERE_IT_WRITES`: a full disk, ...), or any of these raised inside Hydra's
    instantiate."""
    from omegaconf.errors import OmegaConfBaseException

    bad = (ValueError, FileNotFoundError, NotADirectoryError, OmegaConfBaseException)
    cause = underlying(error)
    return isinstance(cause, bad) or (isinstance(cause, OSError) and cause.errno in WHERE_IT_WRITES)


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


def one_line(error: BaseException) -> str:
    """`Type: message` of the error (of its cause, for one raised inside instantiate) on one line."""
    error = underlying(error)
    return " ".join(f"{type(error).__name__}: {error}".split())


if __name__ == "__main__":
    main()
