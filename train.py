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
from omegaconf import DictConfig

os.environ.setdefault("GESTURE_LIT_ROOT", str(Path(__file__).resolve().parent))


@hydra.main(version_base="1.3", config_path="conf", config_name="train")
def main(cfg: DictConfig) -> float:
    from gesture_lit.training import train

    # Lightning installs its own console handlers; let its records go through Hydra's (console + run log)
    # once instead of twice.
    for name in ("lightning", "lightning.pytorch", "lightning.fabric"):
        logging.getLogger(name).handlers.clear()
    metrics = train(cfg)
    return metrics["test"]["kde_mean"]


if __name__ == "__main__":
    main()
