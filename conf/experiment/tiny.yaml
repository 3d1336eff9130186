# @package _global_
# A preset for tests and smoke runs: a few seconds on a CPU. Not a result.
net:
  embed_dim: 8
  hidden_size: 8
  num_layers: 1
gan:
  lr: 1.0e-3
  betas: [0.5, 0.9]
  unroll_steps: 2
data:
  # (its embedded corpus's sizes, which only that corpus has: conf/experiment_data/tiny_synthetic.yaml)
  batch_size: 2
  progress: false
trainer:
  max_steps: 4
  val_check_interval: 2
  enable_progress_bar: false
baseline:
  autoencoder_iterations: 2
  max_train_frames: 64
eval:
  seeds: [0, 1]
  gesture_metrics:
    fgd:                  # a toy FGD extractor: a fraction of a second to train, not a yardstick
      steps: 20
      feature_dim: 8
      channels: [8, 16, 16]
# no report.html (its videos would double a tiny run's time; python -m gesture_lit.commands.report writes one)
report: null
