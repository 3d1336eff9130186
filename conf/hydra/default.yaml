# Run folders are named by time (to the microsecond) and by the overrides, so two jobs started in the same
# second never share a folder, and a sweep's jobs are told apart by what they changed. safe_dirname
# (gesture_lit/infra/naming.py) makes the overrides one bounded folder name: separators and odd characters become
# _, and a name that changed or is over 120 characters ends in a short hash of the full override string.
run:
  dir: ${paths.log_dir}/runs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}_${safe_dirname:${hydra.job.override_dirname}}
sweep:
  dir: ${paths.log_dir}/multiruns/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  subdir: ${hydra.job.num}_${safe_dirname:${hydra.job.override_dirname}}
job:
  chdir: false
  config:
    override_dirname:
      kv_sep: "="
      item_sep: ","
      # values that are paths say nothing about the run (safe_dirname keeps any others in one folder)
      exclude_keys: [data.corpus.root, paths.root_dir, paths.log_dir, paths.cache_dir, resume, ckpt_path]
# A run or sweep folder below a regular file (paths.log_dir=<a file>): one line, exit status 2 (naming.py).
callbacks:
  output_folder:
    _target_: gesture_lit.infra.naming.OutputFolderCheck
