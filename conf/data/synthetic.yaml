# The embedded corpus (gesture_lit/data/synthetic.py): generated on first use into the cache, then read
# through the same WAV + BVH pipeline as a real corpus. Its p(gesture | speech) is known and multimodal.
defaults:
  - /data_base@_here_
corpus:
  _target_: gesture_lit.data.corpus.SyntheticCorpus
  root: ${paths.cache_dir}/synthetic
  n_train: 128          # training utterances (ids 20, 21, ...)
  n_dev: 45             # dev utterances (odd ids from 1093; the paper's 45)
  n_test: 46            # test utterances (even ids from 1092; the paper's 46)
  seed: 0               # the corpus's own seed (independent of the run's seed)
  min_duration_s: 4.0   # utterance durations are uniform in [min, max] seconds
  max_duration_s: 12.0
  sample_rate: 22050    # Hz
  motion_fps: [24, 100] # BVH frame rates, alternating between files (both occur in the paper's corpus)
  f0_base_range_hz: [85.0, 230.0]  # each file's speaker: f0 base uniform in it (Hz); low male to high female
  gain_range_db: [-6.0, 3.0]       # each file's recording level (dB); real recordings differ in level
