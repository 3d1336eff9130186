# Entry config of python sweeps/table1.py: Table 1 of the paper, end to end (Hydra multiruns of train.py, then
# one table). It composes train.py's own config (conf/train.yaml), so any train.py override given here
# (experiment=paper, data=..., gan.lr=..., paths.log_dir=...) is checked by Hydra at once and passed on to
# every sweep, as are the launcher's (hydra/launcher=joblib hydra.launcher.n_jobs=2). The keys the sweeps set
# themselves (model, noise, noise.F, gan.unroll_style, model.train_noise, ...) are refused.
defaults:
  - train
  - _self_
  - override hydra: command

# Names the folder of a multirun's jobs: ${paths.log_dir}/<task_name>/multiruns/ (conf/hydra/command.yaml).
task_name: table1

out: null          # the results folder: <out>/<sweep>/<job>/ and <out>/table1.md, .csv; null: outputs/table1/<time>
dry_run: false     # true: print the commands (the sweeps, then the table) and run nothing
ablations: true    # false: only the paper's rows (no ablation sweeps)
# The training seeds of every row, swept in each sweep; a seed=N override instead trains that one seed.
seeds: [0, 1, 2, 3, 4]

hydra:
  job:
    name: table1
  help:
    header: |
      python sweeps/table1.py: Table 1 of the paper from Hydra multiruns of train.py (sweeps/README.md).
        python sweeps/table1.py hydra/launcher=joblib hydra.launcher.n_jobs=2       # 5 seeds, every row
        python sweeps/table1.py 'seeds=[0,1,2]' ablations=false                     # fewer
        python sweeps/table1.py experiment=paper seed=0 out=outputs/table1/paper    # one seed, paper preset
        python sweeps/table1.py dry_run=true                                        # the commands only
