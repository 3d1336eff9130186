# Entry config of python -m gesture_lit.commands.pretrained (gesture_lit/workflows/ship.py): ship a finished run's
# model inside the package, as the model generate.py uses where no run is found (a maintainer's step; commit
# both files it writes: gesture_lit/pretrained/default.ckpt and default.json).
defaults:
  - paths: default
  - hydra: command
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: pretrained

run: ???       # a finished run folder of python train.py (metrics.json with status ok, checkpoints/)
which: null    # last | best; null: the checkpoint the run's test metrics were computed with

hydra:
  job:
    name: pretrained
  help:
    header: |
      python -m gesture_lit.commands.pretrained run=<run folder>: the run's model becomes the shipped one.
        python -m gesture_lit.commands.pretrained "run='outputs/runs/<date>/<time>_seed=0'"   # quoted: the name holds =
        python -m gesture_lit.commands.pretrained run=<run> which=best
