# The embedded corpus's version 2, as every result before version 3 used it: 128 training utterances, a
# near-still torso, gestures raised and lowered between phrases. Usage: python train.py data=synthetic_v2
defaults:
  - synthetic
  - _self_
corpus:
  version: 2
  n_train: 128
