# A conditional denoising diffusion model of pose sequences given the six prosodic features (not in the paper:
# the "Diffusion" row of Table 1; gesture_lit/models/diffusion.py has each setting's source).
_target_: gesture_lit.models.diffusion.DiffusionModule
channels: 128                      # width of the denoiser's residual blocks (8 blocks of dilated 1-D convolutions)
diffusion_steps: 100               # steps of the forward process, cosine schedule (Nichol & Dhariwal 2021)
sampling_steps: 20                 # DDIM steps at generation (Song et al. 2021), evenly spaced over the 100; an evaluation setting (changing it reuses the trained model)
denoising_steps_per_iteration: 8   # optimizer steps (each on a fresh batch) per iteration of trainer.max_steps
lr: 1.0e-3                         # Adam learning rate
betas: [0.9, 0.999]                # Adam betas (PyTorch's)
gradient_clip: 1.0                 # max gradient norm; null: none
condition_dropout: 0.1             # fraction of training sequences whose speech is hidden (classifier-free guidance)
guidance_scale: 1.0                # w at sampling: 1 is plain conditional sampling, > 1 guides (Ho & Salimans 2022); an evaluation setting
ema_decay: 0.999                   # evaluate and generate with a moving average of the denoiser's weights; null: off
skeleton_output: ${net.skeleton_output}  # the denoiser's x0 keeps the skeleton (conf/train.yaml net)
figure_every: 1                    # log a wrist-height figure every N validations
validation_seed: 1234              # fixed starting noise for dev-set validation
