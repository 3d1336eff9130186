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
  dev_ratio: 0.1
  test_ratio: 0.1
  seed: 0
