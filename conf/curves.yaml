# Entry config of python -m gesture_lit.commands.curves (gesture_lit/workflows/curves.py): learning curves of train.py
# runs, read from their TensorBoard logs (tb/), as one PNG.
defaults:
  - paths: default
  - hydra: command
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: curves

# The run folders (required): one folder, or a list of them, each what `python train.py` wrote.
runs: ???
out: learning_curves.png   # the PNG written (its path is printed)
# false: dev KDE and bone-length error against iteration, one panel each, every run a curve; true: what D
# says at each validation, one panel per GAN run (D(x) on training and dev poses, D(G(z)) on dev speech).
discriminator: false

hydra:
  job:
    name: curves
  help:
    header: |
      python -m gesture_lit.commands.curves runs=<run folder or [folders]>: learning curves of train.py runs.
        python -m gesture_lit.commands.curves 'runs=[outputs/runs/a,outputs/runs/b]' out=docs/results/curves.png
        python -m gesture_lit.commands.curves runs=<GAN run> discriminator=true out=d_curves.png
