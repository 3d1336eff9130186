# Checkpoints are written after each dev evaluation (every trainer.val_check_interval iterations).
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  monitor: null
  save_top_k: 1
  enable_version_counter: false
best_checkpoint:        # the generator with the best dev KDE log-likelihood so far
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best
  monitor: val/kde
  mode: max
  save_top_k: 1
  enable_version_counter: false
