# GENEA 2022 / 2023 (Talking With Hands): root/wav/<name>.wav + root/bvh/<name>.bvh (root: a split's folder,
# e.g. trn/ or trn/main-agent/), 30 fps motion, takes of about a minute (cut at pauses).
# Usage: python train.py data=genea2022 data.corpus.root=/path/trn/main-agent
defaults:
  - folder
  - _self_
corpus:
  speech_dir: wav
  motion_dir: bvh
  motion_fps: 30
skeleton: genea2022   # conf/skeletons.yaml
segment: pauses       # long takes -> utterances (conf/data_base.yaml)
