# @package _global_
# The default preset: sized so that `python train.py` (unrolled CGAN) finishes on 2 CPU cores in about
# 10 minutes. Every deviation from the paper lives here; experiment=paper restores the paper's values.
# Each value was chosen by measurement on the embedded corpus's dev split; the measurements and why are in
# the experiment log, docs/experiments/README.md (one dated entry per round).
net:
  embed_dim: 64
  hidden_size: 64        # LSTM hidden units per direction; paper: 128 (halves the cost of every LSTM pass)
  num_layers: 2
  skeleton_output: true  # G's last layer keeps the skeleton; paper: false, 33 free coordinates
                         # (docs/experiments/2026-12-16-quick-preset-second-round.md)
gan:
  lr: 2.0e-4             # Adam learning rate of D (and of G unless lr_generator); paper: 1e-4
  lr_generator: 1.0e-3   # Adam learning rate of G; paper: as D's. G gets one step per 6 of D's
                         # (docs/experiments/2026-12-16-quick-preset-second-round.md, ...-sixth-round.md)
  betas: [0.5, 0.9]      # Adam betas; paper: PyTorch's (0.9, 0.999)
  unroll_steps: 5        # k, unrolled D steps per G step; paper/official: 10
                         # (docs/experiments/2026-12-14-quick-preset-first-round.md)
  unroll_style: paper
  gradient_clip: 1.0     # max gradient norm of G and D; paper: none
                         # (docs/experiments/2026-12-14-quick-preset-first-round.md)
  # Decay per G step of the moving average of G's weights used to evaluate and generate; paper: null (the
  # last iterate). Within 300 iterations the ramp (1 + n) / (10 + n) < 0.971 is what acts (conf/train.yaml)
  # (docs/experiments/2026-12-16-quick-preset-second-round.md, ...-third-round.md).
  ema_decay: 0.995
  # Weight of the variety loss in G's loss (the closest sample's mean absolute error, scaled units); paper: 0
  # (docs/experiments/2026-12-16-quick-preset-second-round.md; 1 instead of 5:
  # docs/experiments/2026-12-17-quick-preset-fourth-round.md).
  variety_weight: 1.0
  # Samples per speech that the variety loss takes the closest of; paper: none
  # (docs/experiments/2026-12-21-quick-preset-seventh-round.md).
  variety_samples: 6
  # D standardises each pose dimension before scoring; paper: false
  # (docs/experiments/2026-12-16-quick-preset-third-round.md).
  discriminator_standardize: true
  # D also sees each frame's change from the previous one; paper: false
  # (docs/experiments/2026-12-21-quick-preset-eighth-round.md).
  discriminator_velocity: true
  mode_seeking_weight: 0.0  # weight of the mode-seeking term; paper: 0 (docs/experiments/2026-12-16-quick-preset-second-round.md)
data:
  train_crop_frames: 60  # training crop in frames at 20 fps (3 s); paper: whole sequences. An iteration is ~4x
                         # cheaper (docs/experiments/2026-12-17-quick-preset-fifth-round.md)
  motion_scaling: shared_range  # paper: per dimension; see gesture_lit/data/datamodule.py MinMaxScaler
trainer:
  # Iterations of Algorithm 1; paper: 1000 (docs/experiments/2026-12-16-quick-preset-second-round.md).
  max_steps: 300
  val_check_interval: 100  # iterations between dev validations and checkpoints
                           # (docs/experiments/2026-12-17-quick-preset-fifth-round.md)
eval:
  checkpoint: best       # paper: last. The best dev KDE of the validations (every 100 iterations)
baseline:
  # The baseline's own settings within the same 300 iterations, chosen on dev
  # (docs/experiments/2026-12-16-baseline-budget.md).
  autoencoder_iterations: 50  # iterations of the autoencoder stage; the other 250 train the speech encoder
  lr_autoencoder: 3.0e-3  # Adam learning rate of the autoencoder stage; paper/original: 1e-4
  max_train_frames: 256   # frames (61-frame windows) per speech-encoder step; paper: every frame of the batch
