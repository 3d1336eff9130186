# @package _global_
# Learning curves: the quick preset (every setting of it) run on to 1,200 iterations, validating on dev every
# 100. docs/results/learning_curves.png comes from three such runs (docs/results.md, "Learning curves"):
#   python train.py -m experiment=long model=baseline,cgan,unrolled_cgan hydra/launcher=joblib \
#       hydra.launcher.n_jobs=2
#   python -m gesture_lit.commands.curves 'runs=[<the three run folders>]' out=docs/results/learning_curves.png
defaults:
  - quick
trainer:
  max_steps: 1200
  val_check_interval: 100
baseline:
  autoencoder_iterations: 400  # a third of trainer.max_steps, as the quick preset had when the figure was made
  lr_autoencoder: 1.0e-4       # the figure's baseline: the quick preset's value then (now 3e-3)
