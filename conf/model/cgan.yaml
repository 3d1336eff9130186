# @package _global_
# Plain conditional GAN (Algorithm 1 with no unrolled steps): the CGAN* row of Table 1.
# A model config chooses the noise its paper row generates with (conf/noise/); noise=... on the command line
# wins (model=cgan noise=variating: the CGAN (F=40)** row, not a paper row).
defaults:
  - override /noise: repeat
model:
  _target_: gesture_lit.models.gan.GanModule
  noise_dim: 10                    # size of z (paper: 10)
  embed_dim: ${net.embed_dim}
  hidden_size: ${net.hidden_size}
  num_layers: ${net.num_layers}
  lr_generator: ${gan.lr_generator}
  lr_discriminator: ${gan.lr}
  betas: ${gan.betas}
  unroll_steps: 0
  unroll_style: ${gan.unroll_style}
  gradient_clip: ${gan.gradient_clip}
  train_noise: repeat              # one z per sequence during training (paper)
  eval_noise: ${noise.kind}        # noise kind for validation and generation
  F: ${noise.F}                    # Algorithm 2's chunk length in frames at 20 fps (conf/noise/)
  p_repeat: ${noise.p_repeat}      # Algorithm 2's repeat probability (conf/noise/)
  speech_context_frames: ${net.speech_context_frames}  # speech read with its context (conf/train.yaml net)
  skeleton_output: ${net.skeleton_output}  # G's skeleton-keeping output layer (conf/train.yaml net)
  ema_decay: ${gan.ema_decay}      # evaluate with a moving average of G's weights (conf/train.yaml gan)
  ema_warmup: ${gan.ema_warmup}    # how fast that average's span grows (conf/train.yaml gan)
  mode_seeking_weight: ${gan.mode_seeking_weight}  # G pays for ignoring its noise (conf/train.yaml gan)
  variety_weight: ${gan.variety_weight}        # G learns the real motion from its closest sample (conf/train.yaml gan)
  variety_samples: ${gan.variety_samples}
  variety_window: ${gan.variety_window}          # the closest sample per window of frames (conf/train.yaml gan)
  discriminator_standardize: ${gan.discriminator_standardize}  # D sees each pose dimension standardised (conf/train.yaml gan)
  discriminator_velocity: ${gan.discriminator_velocity}  # D sees each frame's change too (conf/train.yaml gan)
  discriminator_windows: ${gan.discriminator_windows}  # D also scores windows of frames (conf/train.yaml gan)
  discriminator_window_weight: ${gan.discriminator_window_weight}  # each window length's weight in the losses
  discriminator_window_head: ${gan.discriminator_window_head}  # lstm | mlp: what scores the windows
  mismatched_speech_weight: ${gan.mismatched_speech_weight}  # D also rejects real poses on wrong speech (conf/train.yaml gan)
  mismatched_speech_shift: ${gan.mismatched_speech_shift}    # 0: another sequence's speech; n: its own, n frames off
  feature_matching_weight: ${gan.feature_matching_weight}  # G matches D's mean features (conf/train.yaml gan)
  r1_weight: ${gan.r1_weight}      # D's gradient on the real motion is penalised (conf/train.yaml gan)
  r1_lazy: ${gan.r1_lazy}          # ... in the first D step of each iteration only (conf/train.yaml gan)
  figure_every: 1                  # log a wrist-height figure every N validations
  validation_seed: 1234            # fixed noise for dev-set validation
  validation_samples: 1            # dev generations val/kde (the best checkpoint's score) averages
  lr_schedule: ${gan.lr_schedule}  # learning-rate schedule of both networks (conf/train.yaml gan)
  lr_schedule_iterations: ${trainer.max_steps}  # a schedule's length: the run's iterations
