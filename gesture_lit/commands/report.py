"""`python -m gesture_lit.commands.report run=<run folder> [out=<file.html>]`: a run's self-contained HTML report
(`gesture_lit.workflows.report` says what it holds). A Hydra app on conf/report.yaml (`--help`); exit status 0,
2 for bad input, 130 / 143 when interrupted (`gesture_lit.commands.runner`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.workflows.report import (
    ReportError,
    write_report,
)


def report(cfg: DictConfig) -> list[Path]:
    """Write the report of the settings of conf/report.yaml; returns [the page written]."""
    if OmegaConf.is_missing(cfg, "run"):
        raise ReportError("run=<run folder> is required")
    settings = {k: cfg[k] for k in ("out", "utterances", "samples", "seed", "max_seconds", "size")}
    return [write_report(str(cfg.run), **settings)]


# Bad input: these errors, reported in one line, exit status 2; interrupted: no page is written.
app = command_app("report", report, (ReportError, FileNotFoundError, ValueError), 2, "no report written")


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status (see the module docstring)."""
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
