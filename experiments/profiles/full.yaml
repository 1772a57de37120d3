# The paper's schedule (III.B): offline stages of 400 epochs (empty road, then each subtask alone),
# 1000 test epochs with every subtask present with probability 0.5 (learning continues), then 200
# evaluation epochs that act greedily and do not learn (Table II). The reference drivers (blind cruise at
# 5 m/s, the privileged and the causal yielding rules) drive the same evaluation epochs and nothing else.
env: hmp/Intersection-v1      # scenario v1: conflicts timed to the host's arrival (v0.yaml: the first sweep's)
seeds: 5
methods: [mps, ddpg, qlearning, td3, blind, privileged, causal, causal-nearest, imitation]  # td3: a reference learner (issue 32), not the paper's; causal(-nearest): the ceiling, imitation: DAgger of it (issue 40)
checkpoint_every: 50          # epochs; also at every stage end
record_eval_episodes: 5       # the first N evaluation epochs are saved for replay, Fig. 6 and drivers.md
probe_episodes: 50            # greedy probes of each task (empty road, each subtask alone) after each learning stage
probe_episodes_by_method:     # Q-learning learns at the env's cost (0.15 ms a step), so 50 probes cost 17-19% of
  qlearning: 15               # its run (v1 sweep, durations.md); 15, the first 15 of the 50 seeds, keep them < 10%
record_probe_episodes: 1      # ... of which the first of each subtask probe after stage 3 and after the test is saved
greedy_evals:                 # greedy, non-learning checkpoint evaluations in the test stage (docs/protocol.md)
  every_test_epochs: 100      # after test epochs 100, 200, ..., 1000: five of them in the last 500 test epochs
  episodes: 40                # each, on the evaluation setting and their own seeds: <= 5% of a DDPG or MP run
  episodes_by_method: {qlearning: 15}  # Q-learning's run takes 5.3 min: 15 (the first 15 seeds) keep it < 5%
stages:
  - {name: stage0_empty, epochs: 400, learn: true, presence: {lane_change: 0.0, left_turn: 0.0, u_turn: 0.0}}
  - {name: stage1_lane_change, epochs: 400, learn: true, presence: {lane_change: 1.0, left_turn: 0.0, u_turn: 0.0}}
  - {name: stage2_left_turn, epochs: 400, learn: true, presence: {lane_change: 0.0, left_turn: 1.0, u_turn: 0.0}}
  - {name: stage3_u_turn, epochs: 400, learn: true, presence: {lane_change: 0.0, left_turn: 0.0, u_turn: 1.0}}
  - {name: test, epochs: 1000, learn: true, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
  - {name: eval, epochs: 200, learn: false, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
