# Entry config of python -m gesture_lit.commands.score (gesture_lit/workflows/score.py): any system's motion scored
# against a corpus as Table 1 scores a model (the KDE protocol, the motion measures, FGD, BC, the timing
# score, L1 diversity, CCA), printed and written as JSON.
defaults:
  - paths: default
  - hydra: command
  # The metrics' settings, the training's (conf/metrics/standard.yaml explains each).
  - metrics@metrics: standard
  - /skeletons@skeleton_maps   # conf/skeletons.yaml: every skeleton map (for `skeleton`)
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: scores

# The motion scored (required): a .npy or .bvh file, or a folder of them; <stem>_sample<k> files are samples
# k of the utterance <stem> (what generate.py writes), scored as generation seeds.
generated: ???
# Which files of a `generated` folder: npy | bvh | null (both; one stem in both formats is then an error).
# generate.py writes both for each sample: the .npy holds its positions as generated, the .bvh their export.
generated_type: null
# The real motion (required): a folder of paired <stem>.wav + <stem>.bvh or .npy (without a WAV, no BC and no
# timing), or a corpus in the paper's layout (speech/audioN.wav + motion/gestureN.bvh, utterances named audioN).
real: ???
split: test          # of a paper-layout `real`: train | dev | test | all (a paired folder: all its files)
# The FGD extractor: a .pt of .cache/fgd/ (a run's metrics.json names the one it used: fgd_extractor.key),
# a folder of training motion to train one on (paired folder, or paper layout: its train split), or null:
# trained on the real motions themselves. Trained ones are cached in metrics.cache_dir.
reference: null
# The scores' JSON. null: ${paths.log_dir}/scores/<generated folder or file name>.json
out: null

# How motion is read (conf/data_base.yaml's meaning; the defaults are Table 1's).
joints: [Spine, Spine1, Neck, Head, Head_End, LeftArm, LeftForeArm, LeftHand, RightArm, RightForeArm, RightHand]
# Another skeleton's names for the 11 joints: a map of conf/skeletons.yaml (wins over `joints`), or auto (the
# first map whose names are all nodes of the first real BVH); null: `joints`.
skeleton: null
fps: 20.0                    # frames per second of .npy files, and what .bvh files are resampled to
resample_method: interpolate # interpolate | paper (gesture_lit/data/bvh.py resample)
translation_channels: false  # false ignores every BVH position channel (root at its OFFSET), as the paper
align_tolerance_s: 1.0       # a generated and a real motion further apart in duration are an error

hydra:
  job:
    name: score
  help:
    header: |
      python -m gesture_lit.commands.score: score any system's motion against a corpus, as Table 1 does.
        python -m gesture_lit.commands.score generated=outputs/generated/audio1092 real=.cache/synthetic
        python -m gesture_lit.commands.score generated=<folder of .bvh/.npy> real=<folder of .wav + .bvh> reference=.cache/fgd/<key>.pt
      Writes every score (KDE protocol, motion measures, FGD, BC, timing, L1 diversity, CCA) to out= as JSON.
