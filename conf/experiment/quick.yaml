# @package _global_
# The default preset: sized so that `python train.py` finishes on 2 CPU cores in about 10 minutes.
# Every deviation from the paper lives here (experiment=paper restores the paper's values); see the README
# section "The quick preset" for the measurements behind these choices.
net:
  embed_dim: 64
  hidden_size: 64        # paper: 128
  num_layers: 2
gan:
  lr: 2.0e-4             # paper: 1e-4
  betas: [0.5, 0.9]      # paper: (0.9, 0.999)
  unroll_steps: 5        # paper/official: 10
  unroll_style: paper
  gradient_clip: null
trainer:
  max_steps: 600         # iterations; paper: 1000
  val_check_interval: 100
baseline:
  autoencoder_iterations: 300
