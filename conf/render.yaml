# Entry config of python -m gesture_lit.commands.render (gesture_lit/workflows/render.py): a stick-figure video (front and side
# views, the speech as sound track) of generated or recorded motion.
defaults:
  - paths: default
  - hydra: command
  - _self_

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: rendered

# The motion (required; `python -m gesture_lit.commands.render <file>` is short for motion=<file>): a .npy of (T, 33)
# positions (the 11 upper-body joints, joint-major x, y, z) at `fps`, or a .bvh (the FK positions of every
# node, translation channels applied, drawn with the bones of its hierarchy, resampled to 20 fps).
motion: ???
audio: null        # WAV muxed in as the sound track (AAC), cut to the motion's duration; null: no sound
# The .mp4 written (its path is printed). null: the motion's path with the suffix .mp4, in a multirun
# <the job's own folder>/<motion name>.mp4.
out: null
fps: 20            # frame rate of a .npy motion (a .bvh gives its own)
max_seconds: null  # render only the first max_seconds seconds; null: all of it
size: 960x480      # width x height in pixels, both even (the H.264 encoder needs even sizes)
title: null        # shown above the figure; null: the motion file's name

hydra:
  job:
    name: render
  help:
    header: |
      python -m gesture_lit.commands.render: a stick-figure video (.mp4, with sound) of a .npy or .bvh motion.
        python -m gesture_lit.commands.render motion.npy audio=speech.wav     # writes motion.mp4 beside it
        python -m gesture_lit.commands.render motion=clip.bvh max_seconds=10 size=640x320 out=clip.mp4
        python -m gesture_lit.commands.render -m motion=a.npy,b.npy           # a multirun: each job in its own folder
