# Hydra's settings for the commands that write files at paths the user chooses: generate.py
# (conf/generate.yaml) and python -m gesture_lit.commands.render (conf/render.yaml). A single run writes only its
# outputs: no run folder, no .hydra/, no log file. A multirun (-m) gives each job a folder of its own under
# ${paths.log_dir}/<task_name>/multiruns/, where its outputs go unless out= names a place, so jobs never
# write to the same file; the sweep folder keeps multirun.yaml (the sweep's config).
run:
  dir: .
sweep:
  dir: ${paths.log_dir}/${task_name}/multiruns/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  # job number, then what the job changed (safe_dirname, gesture_lit/infra/naming.py: one bounded folder name)
  subdir: ${hydra.job.num}_${safe_dirname:${hydra.job.override_dirname}}
output_subdir: null
job:
  chdir: false
  config:
    override_dirname:
      kv_sep: "="
      item_sep: ","
      # paths of the model, the folders and the skeleton only lengthen the name (the job number tells
      # jobs apart); what is swept over stays in it: audio=, motion=, seed=, noise.F=, ...
      exclude_keys: [paths.root_dir, paths.log_dir, paths.cache_dir, ckpt, outputs, out, template]
# Hydra's own lines (a multirun's "Launching 4 jobs locally", ...) go to stderr: stdout holds what the
# command reports and the paths of the files it wrote.
hydra_logging:
  handlers:
    console:
      stream: ext://sys.stderr
# --help: the command's header (its primary config sets it), then every setting with its value.
help:
  template: |
    ${hydra.help.header}
    == Settings ==
    Override any with key=value (conf/${hydra.job.config_name}.yaml says what each means):

    $CONFIG
    ${hydra.help.footer}
  footer: |
    --cfg job prints the composed config, -m runs one job per combination of comma-separated values,
    --hydra-help lists Hydra's own options.
# Python's logging is left as it is (warnings on stderr); Hydra configures no handlers for the job.
job_logging:
  root: null
# A run or sweep folder below a regular file (paths.log_dir=<a file>): one line, exit status 2 (naming.py).
callbacks:
  output_folder:
    _target_: gesture_lit.infra.naming.OutputFolderCheck
