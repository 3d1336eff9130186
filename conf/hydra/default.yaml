# Run folders are named by time (to the microsecond) and by the overrides, so two jobs started in the same
# second never share a folder, and a sweep's jobs are told apart by what they changed.
run:
  dir: ${paths.log_dir}/runs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}_${hydra.job.override_dirname}
sweep:
  dir: ${paths.log_dir}/multiruns/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  subdir: ${hydra.job.num}_${hydra.job.override_dirname}
job:
  chdir: false
  config:
    override_dirname:
      kv_sep: "="
      item_sep: ","
      # values that are paths would make nested folders
      exclude_keys: [data.corpus.root, paths.root_dir, paths.log_dir, paths.cache_dir, resume, ckpt_path]
