# The paper's corpus (Takeuchi et al.): root/speech/audioN.wav + root/motion/gestureN.bvh.
# Split: train ids 20-1091, test even ids 1092-1182, dev odd ids 1093-1181.
# Usage: python train.py data=takeuchi data.corpus.root=/path/to/corpus experiment=paper
defaults:
  - /data_base@_here_
corpus:
  _target_: gesture_lit.data.corpus.TakeuchiCorpus
  root: ???
resample_method: paper   # the original protocol's frame dropping (24 fps and 100 fps files)
