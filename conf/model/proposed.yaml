# The paper's proposed model: the unrolled-CGAN generator, generating with variating noise (Algorithm 2,
# chunk length noise.F): the Proposed(F)** rows. Training keeps one z per sequence.
defaults:
  - unrolled_cgan
eval_noise: variating
