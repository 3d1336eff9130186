# @package _global_
# The default preset: sized so that `python train.py` (unrolled CGAN) finishes on 2 CPU cores in about
# 10 minutes. Every deviation from the paper lives here; experiment=paper restores the paper's values.
# Chosen by measurement on the embedded corpus (README, "The quick preset"): with the paper's settings
# (lr 1e-4, whole sequences, per-dimension scaling) nothing useful is learnt in this budget, and without
# unrolling (k = 0 or 3) the discriminator wins outright.
net:
  embed_dim: 64
  hidden_size: 64        # paper: 128 (halves the cost of every LSTM pass)
  num_layers: 2
gan:
  lr: 2.0e-4             # paper: 1e-4
  betas: [0.5, 0.9]      # paper: PyTorch's (0.9, 0.999)
  unroll_steps: 5        # paper/official: 10; k = 3 let D win outright, k = 5 kept D(x), D(G(z)) near 0.5-0.6
  unroll_style: paper
  gradient_clip: 1.0     # paper: none; without it gradient norms swung between 0.1 and 30
data:
  chunk_frames: 60       # paper: whole sequences; 3 s chunks make an iteration ~4x cheaper
  motion_scaling: shared_range  # paper: per dimension; see gesture_lit/data/datamodule.py MinMaxScaler
trainer:
  max_steps: 900         # iterations; paper: 1000
  val_check_interval: 100
baseline:
  autoencoder_iterations: 300
  max_train_frames: 256   # a 2048-window GRU step took 5.6 s on one core
