# Where things go. root_dir is the repository (train.py sets GESTURE_LIT_ROOT); Hydra does not chdir.
root_dir: ${oc.env:GESTURE_LIT_ROOT,.}
# Feature cache and the generated synthetic corpus; shared by all runs.
cache_dir: ${paths.root_dir}/.cache
# Parent of all run folders.
log_dir: ${paths.root_dir}/outputs
# This run's folder (checkpoints/, tb/, metrics.json).
output_dir: ${hydra:runtime.output_dir}
