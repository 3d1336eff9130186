"""`python sweeps/table1.py`: Table 1 of the paper end to end, Hydra multiruns of train.py, then one table.

    python sweeps/table1.py [out=DIR] [dry_run=true] [ablations=false] ['seeds=[0,1,2]' | seed=N]
                            [any train.py override ...] [hydra/launcher=... hydra.launcher.*=...]

A Hydra app on conf/table1.yaml (`--help` lists every setting), which composes train.py's own config: a
train.py override given here is checked at once and passed on to every sweep, as are the launcher's.

1. `model=baseline,cgan,unrolled_cgan`: trains and scores the three * rows and the baseline (each model config
   generates with its paper row's noise: one vector per sequence);
2. `model=proposed noise=variating noise.F=20,30,40,50,60`: the ** rows. The proposed model is the
   unrolled-CGAN generating with variating noise, so these jobs reuse the unrolled-CGAN model that sweep 1
   trained (train.py keeps trained models under `<paths.log_dir>/trained/`) and only evaluate;
3. `model=diffusion`: the "Diffusion" row, beyond the paper (gesture_lit/models/diffusion.py), paired with the
   Unrolled-CGAN* and Proposed (F=40)** rows;
4. the ablation rows (`ablations=false` leaves them out): `gan.unroll_style=kept,official` ("CGAN (k D steps
   kept)": the k extra D steps kept instead of undone; "Unrolled-CGAN (official schedule)": what the released
   code computes), and the proposed model trained with variating noise ("Proposed (F=40, trained with
   variating noise)").

Every sweep runs the training seeds `seeds` (default 0-4) unless a `seed=` override names one; the table's
"Paired differences" compare rows seed by seed (gesture_lit/workflows/table.py).

Each sweep writes to `<out>/<sweep name>/<job number>_<overrides>/`; the table goes to `<out>/table1.md` and
`<out>/table1.csv` (see `gesture_lit.workflows.table`), their paths on stdout; the progress and the table itself go
to stderr. Exit status: 0 with a table (a job failing inside a sweep is recorded in its metrics.json and shows
as a failed row), 2 for a refused override or a sweep that could not run at all (see `gesture_lit.commands.runner`).
See sweeps/README.md.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from gesture_lit import CONFIG_DIR
from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.workflows.table import collect_jobs, format_markdown, table_rows, write_table

# The clone the sweeps run train.py in (conf/'s parent).
REPO_ROOT = CONFIG_DIR.parent

# (sweep name, the overrides that define it); the name is the sweep's folder under --out
SWEEPS = [
    ("models", ["model=baseline,cgan,unrolled_cgan"]),
    ("proposed", ["model=proposed", "noise=variating", "noise.F=20,30,40,50,60"]),
    ("diffusion", ["model=diffusion"]),
]
ABLATION_SWEEPS = [
    ("ablations", ["model=unrolled_cgan", "gan.unroll_style=kept,official"]),
    (
        "variating_training",
        ["model=proposed", "noise=variating", "noise.F=40", "model.train_noise=variating"],
    ),
]
# keys the sweeps set themselves; passing them as extra overrides would fight the sweep definitions
RESERVED_KEYS = {
    "model",
    "noise",
    "noise.F",
    "noise.kind",
    "gan.unroll_style",
    "model.unroll_style",
    "model.train_noise",
    "hydra.sweep.dir",
}
# conf/table1.yaml's own keys: settings of this command, not passed on to train.py
OWN_KEYS = {"out", "dry_run", "ablations", "seeds"}


class Table1Error(ValueError):
    """An override the sweeps set themselves, or a sweep that could not run at all."""


def override_key(override: str) -> str:
    return override.lstrip("+~").partition("=")[0]


def hydra_value(path: Path) -> str:
    """A path as a Hydra override value: quoted where it holds characters Hydra would parse (a comma would
    turn the override into a sweep)."""
    text = str(path)
    if re.fullmatch(r"[\w./-]+", text):
        return text
    return "'" + text.replace("'", "\\'") + "'"


def sweep_commands(
    out_dir: Path, overrides: list[str], ablations: bool = True, seeds: list[int] | None = None
) -> list[tuple[str, Path, list[str]]]:
    """(name, sweep folder, command) of each sweep, to run from the repository root. `overrides` go to every
    sweep; `seeds` (default 0-4) are swept unless `overrides` hold a `seed=`."""
    overrides = list(overrides)
    if not any(override_key(o) == "seed" for o in overrides):
        overrides.append("seed=" + ",".join(str(int(s)) for s in (seeds or [0, 1, 2, 3, 4])))
    commands = []
    for name, sweep in SWEEPS + (ABLATION_SWEEPS if ablations else []):
        sweep_dir = out_dir / name
        command = [
            sys.executable,
            "train.py",
            "-m",
            *sweep,
            *overrides,
            f"hydra.sweep.dir={hydra_value(sweep_dir)}",
        ]
        commands.append((name, sweep_dir, command))
    return commands


def passed_on(task: list[str], hydra: list[str]) -> list[str]:
    """The overrides this command passes on to train.py: its own command line's (`task`: those of conf/train.yaml
    keys and groups, not of `OWN_KEYS`) and the launcher's (`hydra`). Table1Error for the keys the sweeps set."""
    reserved = [o for o in task if override_key(o) in RESERVED_KEYS]
    if reserved:
        raise Table1Error(
            f"{' '.join(reserved)}: set by the Table 1 sweeps themselves; pass other overrides only"
        )
    launcher = [o for o in hydra if override_key(o).startswith(("hydra/launcher", "hydra.launcher"))]
    return [o for o in task if override_key(o) not in OWN_KEYS] + launcher


def has_job_folders(sweep_dir: Path) -> bool:
    return sweep_dir.is_dir() and any(p.parent.name == ".hydra" for p in sweep_dir.rglob("overrides.yaml"))


def table1(cfg: DictConfig) -> list[Path]:
    """Run the sweeps (conf/table1.yaml), then write the table; returns table1.md and table1.csv."""
    overrides = HydraConfig.get().overrides
    forwarded = passed_on(list(overrides.task), list(overrides.hydra))
    if cfg.out is None:
        out_dir = REPO_ROOT / "outputs" / "table1" / datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    else:
        out_dir = Path(str(cfg.out)).expanduser().resolve()
    commands = sweep_commands(out_dir, forwarded, ablations=bool(cfg.ablations), seeds=list(cfg.seeds))

    if cfg.dry_run:
        print(f"# from {REPO_ROOT}", file=sys.stderr)
        for _, _, command in commands:
            print(shlex.join(command))
        dirs = ",".join(str(d) for _, d, _ in commands)
        print(
            shlex.join(["python", "-m", "gesture_lit.commands.table", f"sweeps=[{dirs}]", f"out={out_dir}"])
        )
        return []

    started = time.time()
    for name, sweep_dir, command in commands:
        print(f"[table1] sweep {name}: {shlex.join(command)}", file=sys.stderr, flush=True)
        try:
            # the sweeps' own output (train.py's log) goes to this process's stderr (file descriptor 2): stdout
            # is for the paths written
            completed = subprocess.run(command, cwd=REPO_ROOT, stdout=2)
        except OSError as error:
            raise Table1Error(f"sweep {name} could not start: {error}") from None
        if completed.returncode != 0:
            if not has_job_folders(sweep_dir):
                raise Table1Error(
                    f"sweep {name} could not run (exit code {completed.returncode}, no job folder under "
                    f"{sweep_dir}); see its output above"
                )
            print(
                f"[table1] sweep {name} exited with code {completed.returncode}; its jobs' metrics.json say "
                "which failed and why (they show as failed or missing rows)",
                file=sys.stderr,
                flush=True,
            )

    jobs = collect_jobs(*(d for _, d, _ in commands))
    rows = table_rows(jobs)
    markdown_path, csv_path = write_table(rows, out_dir, jobs)
    print(format_markdown(rows, jobs), file=sys.stderr)
    print(f"[table1] total wall time {time.time() - started:.0f} s", file=sys.stderr)
    return [markdown_path, csv_path]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status (see the module docstring)."""
    app = command_app("table1", table1, (Table1Error,), 2, "the sweeps stopped")
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
