# @package _global_
# experiment=tiny on the embedded corpus (data=synthetic): a few 2-3 s utterances (conf/data/synthetic.yaml
# explains each key). Other corpora have no such keys, so this applies to the embedded one alone.
data:
  corpus:
    n_train: 4
    n_dev: 2
    n_test: 2
    min_duration_s: 2.0
    max_duration_s: 3.0
