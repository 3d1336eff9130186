"""python -m gesture_lit.pretrained run=<run folder>: see the package docstring."""

import sys

from gesture_lit.pretrained import main

sys.exit(main())
