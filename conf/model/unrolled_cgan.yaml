# @package _global_
# Conditional GAN trained with the simplified unrolled discriminator (Algorithm 1), generating with one noise
# vector per sequence (cgan's noise=repeat): the Unrolled-CGAN* row.
defaults:
  - cgan
model:
  unroll_steps: ${gan.unroll_steps}   # k extra D steps per iteration, discarded after G's step (official: 10)
