# Entry config of python -m gesture_lit.commands.coverage (gesture_lit/workflows/coverage.py): how much of a recording's speech
# features lie outside the range of a model's training speech (what generate.py warns about).
defaults:
  - paths: default
  - hydra: command
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: coverage

# The speech (required): a WAV file or a folder (every .wav in it, sorted); several recordings are also
# reported pooled.
audio: ???
# The model whose training range is the yardstick: a run folder or .ckpt. null: the model shipped with the
# package (gesture_lit/pretrained/).
ckpt: null
which: last                 # of a run folder: last | best
outputs: ${paths.log_dir}   # where a run folder given by name is looked up

hydra:
  job:
    name: coverage
  help:
    header: |
      python -m gesture_lit.commands.coverage: the % of each speech feature's frames outside a model's training range.
        python -m gesture_lit.commands.coverage audio=../shared/data/real/cmu_arctic          # the shipped model
        python -m gesture_lit.commands.coverage audio=speech.wav ckpt=outputs/runs/<date>/<run>
