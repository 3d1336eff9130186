# Entry config of python -m gesture_lit.commands.realism (gesture_lit/data/realism.py): how much a corpus's
# motion moves and when (mean displacement per joint, each coordinate's range, wrist speed in speech and in
# pauses), to compare the embedded corpus with captured speech, or your own corpus with both.
defaults:
  - paths: default
  - hydra: command
  - data: synthetic
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: realism
seed: 0          # the data config's batch-sampler seed (unused here)
split: train     # train | dev | test
out: null        # a JSON file for the figures; null: print them only

hydra:
  job:
    name: realism
  help:
    header: |
      python -m gesture_lit.commands.realism: how a corpus's motion moves, beside captured speech's figures.
        python -m gesture_lit.commands.realism                          # the embedded corpus (version 3)
        python -m gesture_lit.commands.realism data=synthetic_v2        # version 2
        python -m gesture_lit.commands.realism data=folder data.corpus.root=/path out=figures.json
