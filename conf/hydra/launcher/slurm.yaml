# @package hydra.launcher
# Sweeps on a SLURM cluster: `python train.py -m ... hydra/launcher=slurm` (or `python sweeps/table1.py
# hydra/launcher=slurm ...`) submits each sweep as one job array through Hydra's submitit launcher
# (hydra-submitit-launcher, the `launchers` extra) and waits for it; each array task is one job of the sweep,
# in its usual job folder. Every key here is a sbatch setting or submitit's; override any on the command line,
# e.g. hydra.launcher.partition=gpu hydra.launcher.timeout_min=720. README, "Sweeps on a cluster".
defaults:
  - submitit_slurm

# sbatch --partition: the queue the jobs go to; null: the cluster's default partition (`sinfo -s` lists them).
partition: null
# sbatch --time, in minutes: the most a job may run before SLURM stops it. A quick-preset job (train and
# evaluate) takes about 10 minutes of one CPU core; a paper-preset unrolled-CGAN-sized row 3-5 hours of one
# core (sweeps/README.md). A job stopped at its limit is requeued (max_num_timeout below) and continues from
# its last checkpoint, so the limit may be shorter than a training.
timeout_min: 360
# sbatch --cpus-per-task: cores for each job. A job computes on torch_threads cores (1 by default) and loads
# data in its own process (data.num_workers=0), so it follows torch_threads; null (torch_threads=null): the
# cluster's default.
cpus_per_task: ${oc.select:torch_threads,1}
# sbatch --gpus-per-node: GPUs for each job. It follows the trainer: trainer=gpu asks for trainer.devices GPUs
# (1), the CPU trainers for none (null: no --gpus-per-node line). gesture_lit/infra/launchers.py slurm_gpus.
gpus_per_node: ${slurm_gpus:${oc.select:trainer.accelerator,cpu},${oc.select:trainer.devices,1}}
# sbatch --mem, in GB per job: the paper preset keeps about 4.6 GiB resident on whole sequences (train.py's
# keep_freed_memory), the quick preset less.
mem_gb: 8
# sbatch --array=0-<n-1>%<this>: at most this many jobs of one sweep run at once. The largest Table 1 sweeps
# have 25 jobs (Proposed: 5 F x 5 seeds) and 15 (the models: 3 x 5 seeds), so 32 runs each sweep whole.
array_parallelism: 32
# How many times a job SLURM stops at its time limit is requeued (preempted jobs are always requeued). The
# requeued job runs again in its own folder and continues the training from its last checkpoint
# (checkpoints/last.ckpt, every trainer.val_check_interval iterations) through the trained-model store.
max_num_timeout: 3
# Seconds before the time limit at which SLURM signals the job (USR2) to requeue it.
signal_delay_s: 120
# The job's name in squeue.
name: gesture-lit-${hydra.job.name}
# Each array's sbatch script, its jobs' stdout and stderr (Hydra's and train.py's log lines) and submitit's
# pickles: one folder per SLURM job id in the sweep folder, beside the job folders.
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
# Anything else sbatch takes, e.g. {account: myproject, qos: long, constraint: a100} or shell lines to run
# before each job (setup: ["module load cuda"]).
additional_parameters: {}
setup: null
