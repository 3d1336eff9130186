# BEAT: root/<speaker id>/<take>.wav + .bvh side by side in one folder per speaker, 120 fps motion, takes of
# about a minute (cut at pauses). The names are unique across speakers; the ratio split draws takes from all.
# Usage: python train.py data=beat data.corpus.root=/path/beat_english
defaults:
  - folder
  - _self_
corpus:
  motion_fps: 120
skeleton: zeggs_beat  # conf/skeletons.yaml
segment: pauses       # long takes -> utterances (conf/data_base.yaml)
