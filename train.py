"""Train a gesture model: `python train.py [group=option ...] [key=value ...]` (see conf/train.yaml).

Examples:
    python train.py                                   # unrolled CGAN on the embedded corpus, quick preset
    python train.py model=baseline seed=3
    python train.py -m noise.F=20,30,40,50,60
    python train.py data=takeuchi data.corpus.root=/data/takeuchi experiment=paper
"""

import logging
import os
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
            raise
        # In a sweep, one failing job must neither stop the others nor vanish: record it and go on.
        record_failure(Path(cfg.paths.output_dir), error)
        logging.getLogger(__name__).exception("job failed; recorded in metrics.json, the sweep goes on")
        return float("nan")
    return metrics.get("test", {}).get("kde_mean", float("nan"))


if __name__ == "__main__":
    main()
