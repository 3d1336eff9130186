# Data-parallel training with Lightning's DDP strategy: devices processes per node, num_nodes nodes.
# GAN steps leave one network without gradients, hence find_unused_parameters.
defaults:
  - cpu
strategy: ddp_find_unused_parameters_true
devices: 2
num_nodes: 1
# Each process draws its own random batches (RandomBatchSampler is seeded by rank); dev/test evaluation
# runs on every process over the whole split.
use_distributed_sampler: false
