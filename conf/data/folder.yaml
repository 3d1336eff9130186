# Any folder of paired <name>.wav + <name>.bvh files.
# Usage: python train.py data=folder data.corpus.root=/path [data.corpus.test_list=test.txt]
defaults:
  - /data_base@_here_
corpus:
  _target_: gesture_lit.data.corpus.FolderCorpus
  root: ???
  train_list: null   # files of names (one per line); a split without a list is drawn by ratio
  dev_list: null
  test_list: null
  dev_ratio: 0.1     # fraction of the names drawn for dev (at least one while one is left to train on)
  test_ratio: 0.1    # the same for test (drawn first)
  seed: 0            # seed of the ratio split
  speech_dir: null   # subfolder of root with the .wav files (searched recursively); null: all of root
  motion_dir: null   # subfolder of root with the .bvh files; null: all of root
  motion_fps: null   # the BVH files' frame rate, checked on each (an error names a file at another); null: any
