# A short look at the MP manager on one subtask: stage 0 (empty road), then the lane-change subtask
# alone, then greedy evaluation with the lane-change vehicle always present. Used by
# novelty_pilot.py (one seed, ~10-15 min per variant on one core).
env: hmp/Intersection-v0   # the pilots of 2026-12-14 ran on scenario v0
seeds: 1
methods: [mps]
checkpoint_every: 1000
record_eval_episodes: 0
stages:
  - {name: stage0_empty, epochs: 250, learn: true, presence: {lane_change: 0.0, left_turn: 0.0, u_turn: 0.0}}
  - {name: stage1_lane_change, epochs: 250, learn: true, presence: {lane_change: 1.0, left_turn: 0.0, u_turn: 0.0}}
  - {name: eval, epochs: 60, learn: false, presence: {lane_change: 1.0, left_turn: 0.0, u_turn: 0.0}}
