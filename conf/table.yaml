# Entry config of python -m gesture_lit.commands.table (gesture_lit/workflows/table.py): Table 1 from the job folders of
# any sweeps of train.py (sweeps/table1.py runs them and calls the same code).
defaults:
  - paths: default
  - hydra: command
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: table

# The folders to read (required): a folder, or a list of them ('sweeps=[a,b]'); every job folder under each
# (a folder holding .hydra/overrides.yaml, at any depth) is read, so a sweeps/table1.py out= folder reads whole.
sweeps: ???
# Where table1.md and table1.csv go. null: the first of `sweeps`.
out: null

hydra:
  job:
    name: table
  help:
    header: |
      python -m gesture_lit.commands.table: Table 1 (table1.md, table1.csv) from train.py sweep folders.
        python -m gesture_lit.commands.table sweeps=outputs/table1/<date>                  # a sweeps/table1.py folder
        python -m gesture_lit.commands.table 'sweeps=[outputs/a/models,outputs/b/proposed]' out=docs/results
