# A first look in minutes: the full schedule's stages with their epochs scaled down (full.yaml has the
# paper's). Same stages, same presence, fewer epochs and seeds.
extends: full
seeds: 2
epoch_scale: 0.03             # 400 -> 12, 1000 -> 30, 200 -> 6 epochs
checkpoint_every: 10
record_eval_episodes: 1
probe_episodes: 3             # probes per task at each learning stage's end (full: 50)
probe_episodes_by_method: {}  # the same 3 for every method (full: 15 for Q-learning)
greedy_evals: {every_test_epochs: 10, episodes: 2, episodes_by_method: {}}  # after test epochs 10, 20, 30
agents:                       # the imitation bound's DAgger fit, cut to about a minute (full: 10 rounds of 20 episodes)
  imitation: {rounds: 3, episodes_per_round: 5, gradient_steps_per_round: 300}
