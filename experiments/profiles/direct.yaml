# No curriculum (issue 32): every learner starts on the test setting at epoch 0 (every subtask present
# with probability 0.5, as full's test stage) and learns there for the test stage's 1000 epochs, then the
# same 200 greedy evaluation epochs (Table II) and the same probes after the learning stage. Beside full,
# it shows what the 1600 offline epochs buy. The env seeds are shifted by full's 1600 offline epochs, so
# the 1000 learning epochs are full's test-stage episodes and the evaluation epochs are full's.
extends: full
methods: [ddpg, td3]          # the issue's runs; `--methods mps,qlearning,...` runs any other method on it
epoch_seed_offset: 1600       # = full's four offline stages of 400 epochs
stages:
  - {name: test, epochs: 1000, learn: true, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
  - {name: eval, epochs: 200, learn: false, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
