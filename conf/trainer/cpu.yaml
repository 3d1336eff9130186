# Lightning Trainer. max_steps and val_check_interval are counted in ITERATIONS of Algorithm 1: train.py
# multiplies max_steps by the model's optimizer steps per iteration (global_step counts every optimizer
# step under manual optimization). Gradient clipping is a model setting (gan.gradient_clip), not here.
_target_: lightning.Trainer
accelerator: cpu
devices: 1
max_steps: 1000              # iterations (paper: 1000)
max_epochs: -1
val_check_interval: 100      # iterations between dev evaluations (and checkpoints)
check_val_every_n_epoch: null
num_sanity_val_steps: 0
log_every_n_steps: 1         # iterations between scalar logs
enable_progress_bar: true
enable_model_summary: false
deterministic: false
# Every checkpoint is written to a temporary file in its own folder, fsynced, then renamed (never truncated).
plugins:
  - _target_: gesture_lit.workflows.checkpoint.AtomicCheckpointIO
