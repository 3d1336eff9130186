# GENEA 2020 (the Trinity Speech-Gesture dataset): root/Audio/<name>.wav + root/Motion/<name>.bvh, 60 fps
# motion, takes of several minutes (cut at pauses). Usage: python train.py data=genea2020 data.corpus.root=/path
defaults:
  - folder
  - _self_
corpus:
  speech_dir: Audio
  motion_dir: Motion
  motion_fps: 60
skeleton: genea2020   # conf/skeletons.yaml (auto also finds it)
segment: pauses       # long takes -> utterances (conf/data_base.yaml)
