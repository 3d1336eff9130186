# The embedded corpus (gesture_lit/data/synthetic.py): generated on first use into the cache, then read
# through the same WAV + BVH pipeline as a real corpus. Its p(gesture | speech) is known and multimodal.
# Version 3 (the default) moves as captured speech does (docs/corpus.md); `data=synthetic_v2` is version 2.
defaults:
  - /data_base@_here_
corpus:
  _target_: gesture_lit.data.corpus.SyntheticCorpus
  root: ${paths.cache_dir}/synthetic
  version: 3            # the generator's version: 3, or 2 (a near-still torso, gestures between phrases)
  n_train: 1000         # training utterances (ids 20, 21, ...); the paper's corpus has 1,049 sentences
  n_dev: 45             # dev utterances (odd ids from 1093; the paper's 45)
  n_test: 46            # test utterances (even ids from 1092; the paper's 46)
  seed: 0               # the corpus's own seed (independent of the run's seed)
  min_duration_s: 4.0   # utterance durations lie in [min, max] seconds
  max_duration_s: 12.0
  duration_distribution: uniform  # uniform in [min, max]; paper: the paper corpus's mean of 17 s (a gamma,
  #                                 sd 8 s) within [min, max], e.g. with max_duration_s=45 (version 3 only)
  sample_rate: 22050    # Hz
  motion_fps: [24, 100] # BVH frame rates, alternating between files (both occur in the paper's corpus)
  f0_base_range_hz: [85.0, 230.0]  # each file's speaker: f0 base uniform in it (Hz); low male to high female
  gain_range_db: [-6.0, 3.0]       # each file's recording level (dB); real recordings differ in level
