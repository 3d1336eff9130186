# @package _global_
# The paper's proposed model, the default: the unrolled-CGAN generator, generating with variating noise
# (Algorithm 2, chunk length noise.F): the Proposed (F=<F>)** rows. Training keeps one z per sequence, so it
# trains the unrolled CGAN's model (train.py reuses a stored one). noise=repeat contradicts it (one clear error:
# that is model=unrolled_cgan).
defaults:
  - unrolled_cgan
  - override /noise: variating
model:
  eval_noise: variating
