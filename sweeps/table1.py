"""Regenerate Table 1 of the paper end to end: Hydra multiruns of train.py, then one table.

    python sweeps/table1.py [--out DIR] [--dry-run] [--no-ablations] [extra hydra overrides ...]

1. `model=baseline,cgan,unrolled_cgan`: trains and scores the three * rows and the baseline;
2. `model=proposed noise=variating noise.F=20,30,40,50,60`: the ** rows. The proposed model is the
   unrolled-CGAN generating with variating noise, so these jobs reuse the unrolled-CGAN model that sweep 1
   trained (train.py keeps trained models under `<paths.log_dir>/trained/`) and only evaluate;
3. the ablation rows (`--no-ablations` leaves them out): `gan.unroll_style=kept,official` ("CGAN (k D steps
   kept)": the k extra D steps kept instead of undone; "Unrolled-CGAN (official schedule)": what the released
   code computes), and the proposed model trained with variating noise ("Proposed (F=40, trained with
   variating noise)").

Every sweep runs the training seeds `seed=0,1,2,3,4` unless a `seed=` override says otherwise; the table's
"Paired differences" compare rows seed by seed (gesture_lit/eval/table.py).

Each sweep writes to `<out>/<sweep name>/<job number>_<overrides>/`; the table goes to `<out>/table1.md` and
`<out>/table1.csv` (see `gesture_lit.eval.table`). Extra overrides (e.g. `seed=0,1,2`, `experiment=paper`,
`hydra/launcher=joblib`) go to both sweeps; `seed` defaults to 0. The exit code is non-zero only when a sweep
command could not run at all; a job failing inside a sweep is recorded in its metrics.json and shows as a
failed row. See sweeps/README.md.
"""

from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # run as a script from a clone that was not pip-installed
    sys.path.insert(0, str(REPO_ROOT))

from gesture_lit.eval.table import collect_jobs, format_markdown, table_rows, write_table  # noqa: E402

# (sweep name, the overrides that define it); the name is the sweep's folder under --out
SWEEPS = [
    ("models", ["model=baseline,cgan,unrolled_cgan"]),
    ("proposed", ["model=proposed", "noise=variating", "noise.F=20,30,40,50,60"]),
]
ABLATION_SWEEPS = [
    ("ablations", ["model=unrolled_cgan", "gan.unroll_style=kept,official"]),
    (
        "variating_training",
        ["model=proposed", "noise=variating", "noise.F=40", "model.train_noise=variating"],
    ),
]
DEFAULT_SEEDS = "seed=0,1,2,3,4"  # training seeds of every row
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
    out_dir: Path, overrides: list[str], ablations: bool = True
) -> list[tuple[str, Path, list[str]]]:
    """(name, sweep folder, command) of each sweep, to run from the repository root."""
    overrides = list(overrides)
    if not any(override_key(o) == "seed" for o in overrides):
        overrides.append(DEFAULT_SEEDS)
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


def has_job_folders(sweep_dir: Path) -> bool:
    return sweep_dir.is_dir() and any(p.parent.name == ".hydra" for p in sweep_dir.rglob("overrides.yaml"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python sweeps/table1.py",
        description="Run the Table 1 sweeps with train.py and aggregate them into table1.md and table1.csv.",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="results folder (default: outputs/table1/<timestamp>)"
    )
    parser.add_argument("--dry-run", action="store_true", help="print the commands without running them")
    parser.add_argument(
        "--no-ablations", action="store_true", help="only the paper's rows (no ablation sweeps)"
    )
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides passed to every sweep")
    args = parser.parse_intermixed_args(argv)

    reserved = [o for o in args.overrides if override_key(o) in RESERVED_KEYS]
    if reserved:
        parser.error(f"{' '.join(reserved)}: set by the Table 1 sweeps themselves; pass other overrides only")
    if args.out is None:
        out_dir = REPO_ROOT / "outputs" / "table1" / datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    else:
        out_dir = args.out.resolve()
    commands = sweep_commands(out_dir, args.overrides, ablations=not args.no_ablations)

    if args.dry_run:
        print(f"# from {REPO_ROOT}")
        for _, _, command in commands:
            print(shlex.join(command))
        dirs = ",".join(str(d) for _, d, _ in commands)
        print(shlex.join(["python", "-m", "gesture_lit.eval.table", f"sweeps=[{dirs}]", f"out={out_dir}"]))
        return 0

    started = time.time()
    for name, sweep_dir, command in commands:
        print(f"[table1] sweep {name}: {shlex.join(command)}", flush=True)
        try:
            completed = subprocess.run(command, cwd=REPO_ROOT)
        except OSError as error:
            print(f"[table1] sweep {name} could not start: {error}", file=sys.stderr)
            return 1
        if completed.returncode != 0:
            if not has_job_folders(sweep_dir):
                print(
                    f"[table1] sweep {name} could not run (exit code {completed.returncode}, no job folder "
                    f"under {sweep_dir}); see its output above",
                    file=sys.stderr,
                )
                return 1
            print(
                f"[table1] sweep {name} exited with code {completed.returncode}; its jobs' metrics.json say "
                "which failed and why (they show as failed or missing rows)",
                flush=True,
            )

    jobs = collect_jobs(*(d for _, d, _ in commands))
    rows = table_rows(jobs)
    markdown_path, csv_path = write_table(rows, out_dir, jobs)
    print(format_markdown(rows, jobs))
    print(f"[table1] wrote {markdown_path} and {csv_path}")
    print(f"[table1] total wall time {time.time() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
