# The toy model of tests/toy_model.py: the whole of what a new model adds besides its module.
_target_: toy_model.ToyModule
lr: 1.0e-2          # Adam learning rate
figure_every: 0     # no wrist-height figure
