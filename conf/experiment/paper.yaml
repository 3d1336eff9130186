# @package _global_
# The paper's settings (Wu et al. 2021 and the official code): use with its corpus,
#   python train.py data=takeuchi data.corpus.root=/path experiment=paper
net:
  embed_dim: 64
  hidden_size: 128
  num_layers: 2
  skeleton_output: false  # 33 free coordinates
  speech_context_frames: 1  # speech read frame by frame
gan:
  lr: 1.0e-4
  lr_generator: 1.0e-4   # G and D alike
  betas: [0.9, 0.999]
  unroll_steps: 10
  unroll_style: paper
  gradient_clip: null
  ema_decay: null         # the last iterate's weights
  ema_warmup: 10          # (no average: nothing to warm up)
  mode_seeking_weight: 0.0
  variety_weight: 0.0
  discriminator_standardize: false  # D sees the poses as G makes them
  discriminator_velocity: false     # D sees poses, not their frame-to-frame change
  discriminator_windows: []         # D scores frames only
  discriminator_window_head: lstm   # (no windows: nothing scores them)
  feature_matching_weight: 0.0      # G learns from D's verdict alone
  r1_weight: 0.0                    # D's gradient on the real motion is free
  r1_lazy: false                    # (no penalty: nothing to apply lazily)
  mismatched_speech_weight: 0.0     # D sees real motion on its own speech only
  mismatched_speech_shift: 0
data:
  batch_size: 32
  train_crop_frames: null # whole sequences
trainer:
  max_steps: 1000         # the paper keeps the generator of iteration 1000
  val_check_interval: 100
baseline:
  autoencoder_iterations: 1000
  max_train_frames: null  # every frame of the batch
eval:
  checkpoint: last        # the generator of the last iteration
