# Conditional GAN trained with the simplified unrolled discriminator (Algorithm 1): the Unrolled-CGAN* row.
defaults:
  - cgan
unroll_steps: ${gan.unroll_steps}   # k extra D steps per iteration, discarded after G's step (official: 10)
