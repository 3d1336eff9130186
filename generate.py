"""Generate gestures for a speech file: `python generate.py ckpt=<run> audio=<wav> [...]` (see gesture_lit/generate.py)."""

import sys

from gesture_lit.generate import main

if __name__ == "__main__":
    sys.exit(main())
