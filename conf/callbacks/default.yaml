# Checkpoints are written at the end of each epoch, which is one dev evaluation (trainer.val_check_interval
# iterations) long; the trainer's checkpoint plugin (gesture_lit.workflows.checkpoint.AtomicCheckpointIO, conf/trainer)
# writes each to a temporary file in this folder and renames it, so a kill or a full disk never leaves a
# truncated one. The best checkpoint comes first: each callback saves the states of all of them, so last.ckpt
# then records this epoch's best score, and a run continued from it compares against the best so far (in the
# other order last.ckpt held the best score of the epoch before, and a continued run could overwrite a better
# best.ckpt).
best_checkpoint:        # the generator with the best dev KDE log-likelihood so far
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best
  save_on_train_epoch_end: true
  monitor: val/kde
  mode: max
  save_top_k: 1
  enable_version_counter: false
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  save_on_train_epoch_end: true
  monitor: null
  save_top_k: 1
  enable_version_counter: false
