"""Regenerate Table 1 of the paper end to end: `python sweeps/table1.py [out=DIR] [dry_run=true] ...`
(conf/table1.yaml, `--help`; sweeps/README.md). The command itself: gesture_lit/commands/table1.py.
"""

import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # run as a script from a clone that was not pip-installed
    sys.path.insert(0, str(REPO_ROOT))

from gesture_lit.commands.table1 import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
