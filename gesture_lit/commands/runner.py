"""The one runner of every command (`gesture_lit.commands`): train.py, generate.py and the `python -m
gesture_lit.commands.<name>` apps.

Each is a `@hydra.main` app on a config in `conf/` (`CONFIG_DIR`), made by `command_app`, so it has `--help`,
`--cfg job`, tab completion, the override grammar and multirun (`-m`); `conf/hydra/command.yaml` holds the
Hydra settings of all but train.py (conf/hydra/default.yaml). `main(argv)` of each runs the app through
`run_app` and returns the exit status:

    0    every file written (their paths printed on stdout, one a line)
    N    bad input (the command's own status): one line `<command>: <message>` on stderr, no partial outputs;
         in a multirun the failing job says so and the sweep goes on, the status is N at the end (whichever
         launcher runs the jobs: hydra/launcher=joblib runs them in other processes, see `FAILED_JOBS`)
    1    Hydra's own report (an unknown key, a missing config option); in a multirun of a command whose
         jobs survive any error (train.py), a job that failed on something else (its traceback is printed)
    130  Ctrl-C, 143 SIGTERM: the outputs written so far are removed; a multirun stops
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

import hydra
from omegaconf import DictConfig

from gesture_lit import CONFIG_DIR
from gesture_lit.infra import naming
from gesture_lit.infra.interrupt import TERMINATED_STATUS, Terminated, sigterm_as_interrupt

# The environment variable naming the file where a multirun's failing jobs write their status, one a line.
# A job may run in another process (hydra/launcher=joblib), so the status travels in a file: `run_app` makes
# one per command and hands its path to every job through Hydra's hydra.job.env_set, which Hydra sets in the
# job's own process whatever launcher runs it.
FAILED_JOBS = "GESTURE_LIT_FAILED_JOBS"


def run_app(app: Callable[[], None], argv: Sequence[str] | None = None) -> int:
    """Run the `@hydra.main` function `app` on `argv` (default: the process's own arguments) and return
    the exit status (see the module docstring)."""
    # Hydra names folders with ${safe_dirname:...}; registered again in case another app replaced it.
    naming.register_resolvers()
    saved = sys.argv
    arguments = list(saved[1:] if argv is None else argv)
    with tempfile.TemporaryDirectory(prefix="gesture-lit-") as folder:
        failed = Path(folder) / "failed_jobs"
        failed.touch()
        sys.argv = [
            saved[0] if saved else "gesture-lit",
            *arguments,
            f"++hydra.job.env_set.{FAILED_JOBS}={failed}",
        ]
        try:
            app()
        except SystemExit as stop:
            if stop.code is None or isinstance(stop.code, int):
                return stop.code or 0
            print(stop.code, file=sys.stderr)
            return 1
        finally:
            sys.argv = saved
        statuses = failed.read_text().split()
    return int(statuses[0]) if statuses else 0


def in_multirun() -> bool:
    """Whether the job running is one of a multirun's (Hydra's -m)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def run_job(
    work: Callable[[], list[Path]],
    name: str,
    bad_input: tuple[type[BaseException], ...],
    bad_status: int,
    interrupted: str,
    sweep_survives_errors: bool = False,
    sigterm: bool = True,
) -> None:
    """Run one job of a command: `work()` writes its files and returns their paths, printed on stdout.

    An error of a `bad_input` type is reported in one line `<name>: <message>` and ends a single run with
    `bad_status`; a multirun records the status and goes on with its next job. Any other error is a bug and
    raised with its traceback; with `sweep_survives_errors` a multirun prints the traceback, records status 1
    and goes on (one failing job neither stops the others nor vanishes). Ctrl-C and, with `sigterm`, SIGTERM
    (raised as `Terminated` while the job runs) print `<name>: <reason>; <interrupted>` and end the process with
    130 / 143, a multirun included; without `sigterm` the process keeps its own SIGTERM handling (a launcher's).
    """
    try:
        with sigterm_as_interrupt() if sigterm else contextlib.nullcontext():
            written = work()
    except KeyboardInterrupt as error:
        print(f"{name}: {error or 'interrupted'}; {interrupted}", file=sys.stderr)
        raise SystemExit(TERMINATED_STATUS if isinstance(error, Terminated) else 130) from None
    except Exception as error:
        bad = isinstance(error, bad_input)
        if not bad and not (sweep_survives_errors and in_multirun()):
            raise
        if bad:
            print(f"{name}: {' '.join(str(error).split())}", file=sys.stderr)
        else:
            traceback.print_exc()
            print(f"{name}: the job failed (traceback above); the sweep goes on", file=sys.stderr)
        if not in_multirun():
            raise SystemExit(bad_status) from None
        if os.environ.get(FAILED_JOBS):  # run_app's file (see FAILED_JOBS)
            with open(os.environ[FAILED_JOBS], "a") as failed:
                failed.write(f"{bad_status if bad else 1}\n")
        return
    for path in written:
        print(path)


def command_app(
    config_name: str,
    work: Callable[[DictConfig], list[Path]],
    bad_input: tuple[type[BaseException], ...],
    bad_status: int,
    interrupted: str,
    **job_options,
) -> Callable[[], None]:
    """The `@hydra.main` app on `conf/<config_name>.yaml` whose every job runs `work(cfg)` through `run_job`
    (reports named `config_name`; `job_options`: `run_job`'s `sweep_survives_errors` and `sigterm`)."""

    def job(cfg: DictConfig) -> None:
        run_job(lambda: work(cfg), config_name, bad_input, bad_status, interrupted, **job_options)

    job.__doc__ = f"One {config_name} job (a multirun runs one per combination of the values swept)."
    return hydra.main(version_base="1.3", config_path=str(CONFIG_DIR), config_name=config_name)(job)
