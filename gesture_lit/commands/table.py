"""`python -m gesture_lit.commands.table sweeps=<folder or [folders]> [out=<folder>]`: Table 1 from the job folders
of sweeps (`gesture_lit.workflows.table`), written as table1.md and table1.csv. A Hydra app on conf/table.yaml
(`--help`); exit status 0, 2 for bad input (`gesture_lit.commands.runner`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import OmegaConf

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.workflows.table import (
    collect_jobs,
    format_markdown,
    split_name,
    table_rows,
    write_table,
)


class TableError(ValueError):
    """Bad input to the table command (no such folder, no job folder in it); the message says which."""


def table_command(cfg) -> list[Path]:
    """Collect the jobs under `cfg.sweeps`, write table1.md and table1.csv to `cfg.out` (conf/table.yaml) and
    print the table; returns the two files. Missing and failed jobs are rows of the table, not errors."""
    if OmegaConf.is_missing(cfg, "sweeps"):
        raise TableError("sweeps=<folder> (or 'sweeps=[<folder>,...]') is required")
    sweeps = cfg.sweeps
    folders = [Path(str(s)).expanduser() for s in (sweeps if OmegaConf.is_list(sweeps) else [sweeps])]
    if not folders:
        raise TableError("sweeps: an empty list")
    try:
        jobs = collect_jobs(*folders)
    except FileNotFoundError as error:
        raise TableError(str(error)) from None
    if not jobs:
        where = ", ".join(str(d) for d in folders)
        raise TableError(f"no job folder (a folder holding .hydra/overrides.yaml) under {where}")
    splits = {split_name(j.metrics) for j in jobs if isinstance(j.metrics, dict)}
    if len(splits) > 1:
        raise TableError(
            f"the jobs were scored on different splits ({', '.join(sorted(splits))}): one table each"
        )
    rows = table_rows(jobs)
    out = Path(str(cfg.out)).expanduser() if cfg.out is not None else folders[0]
    markdown_path, csv_path = write_table(rows, out, jobs)
    print(format_markdown(rows, jobs))
    print(f"{len(jobs)} jobs read", file=sys.stderr)
    return [markdown_path, csv_path]


def main(argv: list[str] | None = None) -> int:
    """`python -m gesture_lit.commands.table sweeps=<folder or [folders]> [out=<folder>]`: a Hydra app on
    conf/table.yaml (`--help` lists every setting). 0 when a table was written (missing jobs are rows of it),
    2 for bad input (one line), see `gesture_lit.commands.runner`."""
    return run_app(command_app("table", table_command, (TableError, OSError), 2, "nothing written"), argv)


if __name__ == "__main__":
    sys.exit(main())
