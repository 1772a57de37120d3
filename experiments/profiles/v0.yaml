# The first sweep (2026-12-13/14), archived in experiments/results/v0/: the paper's schedule (full.yaml) on
# scenario v0, whose vehicles set off at fixed host positions, so a host that creeps meets no conflict.
# `hmp reproduce --profile v0` keeps the archived runs (finished) and writes to experiments/results/v0/.
extends: full
env: hmp/Intersection-v0
methods: [mps, ddpg, qlearning]
probe_episodes_by_method: {}  # as the v0 runs were made (before full.yaml gave Q-learning 15)
greedy_evals: null            # as the v0 runs were made (before the checkpoint evaluations)
