# Entry config of generate.py (gesture_lit/commands/generate.py): gestures for any speech file with a trained run.
# Each sample k writes <wav name>_sample<k>.npy (T x 33 positions, file units, 20 fps), .bvh (the full
# skeleton, by inverse kinematics) and, with video, .mp4 (stick figure with the speech as sound track).
defaults:
  - paths: default
  - hydra: command
  # The noise kind: noise=repeat (one vector per utterance) or noise=variating (Algorithm 2); not given,
  # the checkpoint's. Only the kind is taken from conf/noise/: F and p_repeat below stay the checkpoint's
  # unless given.
  - noise: null
  # Algorithm 2's own settings (conf/noise/variating.yaml), used where noise=variating asks a model trained with
  # one vector per sequence (which records no F or p_repeat) for variating noise and none are given.
  - /noise@algorithm2: variating
  - /skeletons@skeleton_maps   # conf/skeletons.yaml: every skeleton map, as skeleton_maps (for `skeleton`)
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: generated

# The trained model: a finished run's folder (its checkpoints/<which>.ckpt, or for a run that reused a trained
# model, the store entry its metrics.json names) or a .ckpt file. null: the newest checkpoints/<which>.ckpt of a
# finished run under `outputs` (its metrics.json records the test evaluation), or where there is none the model
# shipped inside the package (gesture_lit/pretrained/).
ckpt: null
which: last          # last | best (the best dev KDE of the run)
outputs: ${paths.log_dir}   # where ckpt=null looks for runs
# The speech (required): a WAV file (any sample rate, mono or stereo), or a folder: every .wav in it, sorted.
audio: ???
noise:
  # null: the checkpoint's; for a model trained with one vector per sequence, algorithm2's (above)
  F: null            # chunk length in frames of variating noise (Algorithm 2)
  p_repeat: null     # probability that a chunk repeats the previous chunk's vector
seed: 0              # sample k uses generation seed seed + k, a draw of its own per speech file (noise_seed)
samples: 3           # samples per speech file
# Folder of the samples. null: ${paths.log_dir}/generated/<wav name>, in a multirun the job's own folder; in a
# multirun with out=, each job writes into its subfolder of out named as the job's folder.
out: null
# Replace files already there (an earlier run's), saying so; false: a run that would replace a file (or a link)
# is refused in one line naming it, before any work.
overwrite: false
# BVH skeleton the samples are exported onto; null: the one stored in the checkpoint (the run's training data).
template: null
# The template is another character: a map of conf/skeletons.yaml naming its nodes for the paper's 11 joints
# (paper, cmu, zeggs_beat, genea2020, genea2022, rigify, reactidle), or auto: the first map whose names all exist
# in the template. The motion is carried over bone by bone onto its proportions, units and axes (the links'
# turns from the rest pose; gesture_lit/workflows/export.py), its other joints at rest. null: the template has the
# model's own joints and gets the positions as generated.
skeleton: null
# Also write an .mp4 per sample; null: where the video writer (the `video` extra, imageio-ffmpeg) is
# installed, with a one-line note where it is not.
video: null
# Warn (one line on stderr per WAV) where more than this fraction of the frames of any speech feature lies
# outside the range of the model's training speech (the min / max over its training split, which the
# checkpoint's speech scaler holds): the model has not seen such speech, and its motion may be still or odd.
# 0.02 is the 2 % that issue 16 asks of the embedded corpus's coverage of real speech; null: no check.
coverage_warning: 0.02

hydra:
  job:
    name: generate
  help:
    header: |
      generate.py: gestures for any speech file with a trained run (.npy, .bvh and .mp4 per sample).
        python generate.py audio=speech.wav                     # 3 samples from the newest run
        python generate.py ckpt=<run folder or .ckpt> audio=<wav or folder> noise=variating noise.F=40
        python generate.py -m audio=a.wav,b.wav seed=0,1 samples=1   # four jobs, each in its own folder
        python generate.py audio=speech.wav template=character.bvh skeleton=auto   # onto another skeleton
      noise=repeat | variating chooses the noise kind (not given: the checkpoint's).
