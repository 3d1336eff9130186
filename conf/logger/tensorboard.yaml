# One TensorBoard log folder per run, inside the run folder: `tensorboard --logdir outputs/` compares runs.
tensorboard:
  _target_: lightning.pytorch.loggers.TensorBoardLogger
  save_dir: ${paths.output_dir}
  name: tb
  version: ""
  default_hp_metric: false
