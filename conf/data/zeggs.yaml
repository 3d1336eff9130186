# ZEGGS (ZeroEGGS): one flat folder of <take>.wav + <take>.bvh, 60 fps motion, takes of 1-10 minutes (cut at
# pauses). Usage: python train.py data=zeggs data.corpus.root=/path/zeggs/clean
defaults:
  - folder
  - _self_
corpus:
  motion_fps: 60
skeleton: zeggs_beat  # conf/skeletons.yaml
segment: pauses       # long takes -> utterances (conf/data_base.yaml)
