"""Every entry point of gesture-lit: one module a command, each a Hydra app run by `runner.run_app` (`--help`
lists its settings, `-m` sweeps; one exit-status policy, `gesture_lit.commands.runner`). A command reads its
config (`conf/<name>.yaml`), calls one workflow (`gesture_lit.workflows`) and reports.

    python train.py ...                               train   train, evaluate, write metrics.json
    python generate.py ...                            generate  gestures for a WAV: .npy, .bvh, .mp4
    python sweeps/table1.py ...                       table1  Table 1 end to end (Hydra multiruns of train.py)
    python -m gesture_lit.commands.table ...          table   Table 1 from the job folders of sweeps
    python -m gesture_lit.commands.score ...          score   any system's motion scored as Table 1 scores a model
    python -m gesture_lit.commands.render ...         render  a stick-figure video with sound
    python -m gesture_lit.commands.report ...         report  a run's self-contained HTML report
    python -m gesture_lit.commands.curves ...         curves  learning curves from runs' TensorBoard logs
    python -m gesture_lit.commands.coverage ...       coverage  speech outside a model's training range
    python -m gesture_lit.commands.realism ...        realism  how a corpus moves
    python -m gesture_lit.commands.pretrained ...     pretrained  ship a run's model inside the package

train.py, generate.py and sweeps/table1.py at the repository root are the three commands of the paper's
workflow, each a file of a few lines that runs its module here.
"""
