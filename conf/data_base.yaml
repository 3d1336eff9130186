# What every corpus shares: the feature pipeline and batching (gesture_lit/data/datamodule.py). Each
# option of the data group (conf/data/*.yaml) starts from it (`- /data_base@_here_`); it lives outside
# conf/data/ so that it is not offered as a data option of its own.
defaults:
  - /skeletons@skeleton_maps   # conf/skeletons.yaml: every skeleton map, as data.skeleton_maps
  - _self_
_target_: gesture_lit.data.datamodule.GestureDataModule
cache_dir: ${paths.cache_dir}/features
# Which BVH nodes play the paper's 11 upper-body joints (33 values a frame: Spine, Spine1, Neck, Head,
# Head_End, LeftArm, LeftForeArm, LeftHand, RightArm, RightForeArm, RightHand): a map of conf/skeletons.yaml
# (paper: those very names; cmu, zeggs_beat, genea2020, genea2022, rigify, reactidle), or auto: the first map
# whose names all exist in the first training BVH (else one error: the missing joints, the closest names).
skeleton: paper
# The nodes by name instead, in the paper's order (e.g. [Spine, Spine1, Neck, Head, HeadEnd, ...]); given, it
# wins over data.skeleton. null: the names data.skeleton gives (the run's checkpoint stores them here).
joints: null
fps: 20.0                   # model frame rate
resample_method: interpolate # interpolate (time-based, any rate) | paper (24 fps: drop every 6th; 100: every 5th)
translation_channels: false # the paper ignores all position channels (root fixed at its OFFSET)
align_tolerance_s: 1.0      # larger speech/motion duration mismatch is an error
n_mfcc: 26                  # MFCCs per frame for the deterministic baseline
# Long takes cut into utterances (gesture_lit/data/segment.py), after the corpus has split its takes (a take's
# pieces stay in its split); the cut points go to segments.json in the run folder. none: each file is one
# utterance; pauses: cut in the middle of speech pauses found from the intensity; fixed: pieces of
# segment_length_s. Where the corpus leaves no take for dev, the last piece of each training take is dev.
segment: none
segment_min_pause_s: 0.5      # pauses: the shortest quiet stretch (s) that is cut at
segment_silence_db: 25.0      # pauses: quiet = this many dB below the take's loud level (its 95th percentile)
segment_length_s: 10.0        # fixed: the length (s) of each piece
segment_min_utterance_s: 2.0  # pauses, fixed: a piece shorter than this (s) joins its neighbour
segment_max_utterance_s: 15.0 # pauses: a longer piece (s) is cut at its quietest moment; null: no limit
batch_size: 32              # m in Algorithm 1: random whole sequences per batch
iterations_per_epoch: null  # iterations between epoch ends; null: one pass over the training set
train_crop_frames: null     # training crop in frames (at fps): null trains on whole utterances (paper),
                            # an int cuts each training utterance into crops that long (dev and test stay whole)
eval_batch_size: 16
num_workers: 0
seed: ${seed}
# per_dimension (paper): each pose value min-max scaled to (-1, 1); shared_range: one scale for all
motion_scaling: per_dimension
# null (paper): none; a number: the smallest range (cm) a pose value is scaled by, so that a near-constant
# coordinate keeps its true size instead of being stretched over (-1, 1) (gesture_lit/data/datamodule.py)
motion_range_floor: null
progress: true
