"""Generate gestures for speech: `python generate.py [ckpt=<run>] audio=<wav or folder> [key=value ...]`.

A Hydra app on conf/generate.yaml (see gesture_lit/commands/generate.py): `--help` lists the settings, `-m` sweeps.

Examples:
    python generate.py audio=speech.wav                              # 3 samples from the newest run
    python generate.py ckpt=<run folder> audio=speech.wav noise=variating noise.F=40
    python generate.py -m audio=a.wav,b.wav seed=0,1 samples=1       # four samples, one folder per job
"""

import os
import sys
from pathlib import Path

os.environ.setdefault("GESTURE_LIT_ROOT", str(Path(__file__).resolve().parent))

from gesture_lit.commands.generate import main  # noqa: E402  (after GESTURE_LIT_ROOT: conf/paths reads it)

if __name__ == "__main__":
    sys.exit(main())
