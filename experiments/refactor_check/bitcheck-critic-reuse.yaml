# The same shortening of the `mps-critic-reuse` profile (see README.md): the critic-guided decision layer.
extends: mps-critic-reuse
seeds: 1
epoch_scale: 0.06
checkpoint_every: 10
record_eval_episodes: 1
probe_episodes: 3
probe_episodes_by_method: {}
greedy_evals: {every_test_epochs: 20, episodes: 2, episodes_by_method: {}}
