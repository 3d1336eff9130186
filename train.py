"""Train a gesture model: `python train.py [group=option ...] [key=value ...]` (see conf/train.yaml, `--help`).

Examples:
    python train.py                                   # the proposed model on the embedded corpus, quick preset
    python train.py model=baseline seed=3
    python train.py -m noise.F=20,30,40,50,60
    python train.py data=takeuchi data.corpus.root=/data/takeuchi experiment=paper

The command itself: gesture_lit/commands/train.py.
"""

import os
import sys
from pathlib import Path

os.environ.setdefault("GESTURE_LIT_ROOT", str(Path(__file__).resolve().parent))

from gesture_lit.commands.train import main  # noqa: E402  (after GESTURE_LIT_ROOT: conf/paths reads it)

if __name__ == "__main__":
    sys.exit(main())
