"""A stand-in for a SLURM cluster on this machine: `sbatch`, `srun` and `sacct` commands that run a job array's
tasks here, each with the environment SLURM gives a task (SLURM_JOB_ID, SLURM_ARRAY_JOB_ID, SLURM_ARRAY_TASK_ID,
SLURM_PROCID, ...), at most the array's `%N` at a time. Enough for Hydra's submitit launcher to submit a sweep,
its jobs to run the way they would on a cluster node, and the launcher to collect their results; `sbatch` keeps
each script it is given in $FAKE_SLURM_LOG.

    install(folder)  # writes the commands there; put the folder first on PATH
"""

from __future__ import annotations

import sys
from pathlib import Path

SBATCH = """
import os, re, subprocess, sys
from pathlib import Path

script = Path(sys.argv[-1])
text = script.read_text()
log = Path(os.environ["FAKE_SLURM_LOG"])
log.mkdir(parents=True, exist_ok=True)
job = str(4200 + len(list(log.glob("*.sh"))))
(log / f"{job}.sh").write_text(text)
flags = dict(re.findall(r"^#SBATCH --([\\w-]+)=?(.*)$", text, flags=re.M))
command = [sys.executable, str(Path(__file__).with_name("run_tasks")), str(script), job]
command += [flags.get("array", ""), flags.get("job-name", "")]
subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
print(f"Submitted batch job {job}")
"""

RUN_TASKS = """
import os, re, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

script, job, array, name = sys.argv[1:5]


def run(task):
    env = dict(os.environ, SLURM_JOB_NAME=name or "job", SLURM_NTASKS="1", SLURM_JOB_NUM_NODES="1",
               SLURM_NODEID="0", SLURM_PROCID="0", SLURM_LOCALID="0", SLURM_JOB_NODELIST="localhost",
               SLURM_NODELIST="localhost", SLURM_CPUS_ON_NODE="1", SLURM_JOB_ID=job)
    if task is not None:
        env.update(SLURM_JOB_ID=str(int(job) * 1000 + task), SLURM_ARRAY_JOB_ID=job, SLURM_ARRAY_TASK_ID=str(task))
    subprocess.run(["bash", script], env=env)


if array:
    first, last, parallel = map(int, re.fullmatch(r"(\\d+)-(\\d+)%(\\d+)", array).groups())
    with ThreadPoolExecutor(parallel) as pool:
        list(pool.map(run, range(first, last + 1)))
else:
    run(None)
"""

SRUN = """
import os, subprocess, sys

args, files = sys.argv[1:], {}
while args and args[0].startswith("--"):
    flag = args.pop(0)
    if flag in ("--output", "--error"):
        files[flag] = args.pop(0)


def name(pattern):
    env = os.environ
    for key, value in (("%A", env.get("SLURM_ARRAY_JOB_ID", "")), ("%a", env.get("SLURM_ARRAY_TASK_ID", "")),
                       ("%j", env["SLURM_JOB_ID"]), ("%t", "0")):
        pattern = pattern.replace(key, value)
    return pattern


out = open(name(files["--output"]), "a") if "--output" in files else None
err = open(name(files["--error"]), "a") if "--error" in files else None
sys.exit(subprocess.run(args, stdout=out, stderr=err).returncode)
"""

SACCT = """
print("JobID|State|NodeList")  # no states: submitit then waits for each job's result file
"""


def install(folder: Path) -> Path:
    """Write sbatch, srun, sacct (and sbatch's task runner) into `folder`; returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, body in (("sbatch", SBATCH), ("run_tasks", RUN_TASKS), ("srun", SRUN), ("sacct", SACCT)):
        path = folder / name
        path.write_text(f"#!{sys.executable}{body}")
        path.chmod(0o755)
    return folder
