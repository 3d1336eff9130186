# @package _global_
# experiment=tiny on the embedded corpus's version 2 (data=synthetic_v2): the sizes of tiny_synthetic.yaml.
defaults:
  - tiny_synthetic
