# Entry config of python -m gesture_lit.commands.report (gesture_lit/workflows/report.py): one self-contained HTML page of a
# training run, to open in any browser (every figure and video is inside the file).
defaults:
  - paths: default
  - hydra: command
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: reports

# The run folder (required): what `python train.py` wrote, with its metrics.json (and tb/, figures/, the
# checkpoint it evaluated or, for a run that reused a model, its metrics.json's store entry).
run: ???
# The page written (its path is printed); null: <run>/report.html.
out: null
# Test utterances shown as videos (the first of the test split), each as the real motion beside `samples`
# generated samples, with its speech as sound track; 0: no videos.
utterances: 2
samples: 1
seed: 0            # noise seed of the first sample (the k-th sample's is seed + k), as generate.py's
max_seconds: 8     # seconds of each utterance rendered; null: all of it
size: 480x240      # video width x height in pixels, both even (the H.264 encoder needs even sizes)

hydra:
  job:
    name: report
  help:
    header: |
      python -m gesture_lit.commands.report run=<run folder>: one HTML page of a run (metrics beside the references,
      the learning curve, the frame strip, test utterances as videos with their speech), self-contained.
        python -m gesture_lit.commands.report run=outputs/runs/<date>/<time>_<overrides>     # writes <run>/report.html
        python -m gesture_lit.commands.report run=<run> utterances=3 samples=2 out=/tmp/report.html
