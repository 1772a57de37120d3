# A shortened `full` (0.06 of every stage: 24 epochs per offline stage, 60 test, 12 evaluation) whose runs
# exercise every layer (the MP agent makes its 20 MPs) in about 3 minutes each: see README.md.
extends: full
seeds: 1
epoch_scale: 0.06
checkpoint_every: 10
record_eval_episodes: 1
probe_episodes: 3
probe_episodes_by_method: {}
greedy_evals: {every_test_epochs: 20, episodes: 2, episodes_by_method: {}}
