# A one-seed look at the whole protocol on scenario v1, shortened: 200 empty-road epochs, 250 of each
# subtask alone, 300 test epochs, 30 greedy evaluation epochs (10 recorded: who drove), and 30 probe
# episodes per task after each learning stage (retention). ~15-20 min for the MP agent on one core.
# Used by mp_pilot.py to compare MP-manager variants before a sweep (issue 12).
env: hmp/Intersection-v1
seeds: 1
methods: [mps, ddpg]
checkpoint_every: 1000
record_eval_episodes: 10
probe_episodes: 30
record_probe_episodes: 0
stages:
  - {name: stage0_empty, epochs: 200, learn: true, presence: {lane_change: 0.0, left_turn: 0.0, u_turn: 0.0}}
  - {name: stage1_lane_change, epochs: 250, learn: true, presence: {lane_change: 1.0, left_turn: 0.0, u_turn: 0.0}}
  - {name: stage2_left_turn, epochs: 250, learn: true, presence: {lane_change: 0.0, left_turn: 1.0, u_turn: 0.0}}
  - {name: stage3_u_turn, epochs: 250, learn: true, presence: {lane_change: 0.0, left_turn: 0.0, u_turn: 1.0}}
  - {name: test, epochs: 300, learn: true, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
  - {name: eval, epochs: 30, learn: false, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
keep_stage_checkpoints: true
