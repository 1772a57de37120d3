# For the test suite: a few epochs per stage, to exercise every code path in seconds.
extends: full
seeds: 2
epoch_scale: 0.005            # 400 -> 2, 1000 -> 5, 200 -> 1 epoch(s)
checkpoint_every: 3
record_eval_episodes: 1
max_steps: 200               # untrained agents time out: keep each epoch short
probe_episodes: 0             # tests/experiments/test_probes.py switches them on
record_probe_episodes: 0
probe_episodes_by_method: {}
greedy_evals: null            # tests/experiments/test_greedy_evals.py switches them on
agents:                       # the imitation bound's DAgger fit, cut to seconds
  imitation: {rounds: 2, episodes_per_round: 1, gradient_steps_per_round: 10, batch_size: 32}
