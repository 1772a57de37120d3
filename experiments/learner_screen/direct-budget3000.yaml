# Issue 41's budget question ("Does a learner still improve after 1000 test epochs? Run 3000 and see."): the
# direct profile's DDPG, hmp's defaults, learning on the test setting for 3000 epochs instead of 1000, then
# the probes; no evaluation epochs (the question is read from the learning curve; experiments/learner_screen/
# README.md, "The budget, fixed before its runs"). Its first 1000 epochs are the direct profile's own.
extends: direct
methods: [ddpg]
greedy_evals: null
stages:
  - {name: test, epochs: 3000, learn: true, presence: {lane_change: 0.5, left_turn: 0.5, u_turn: 0.5}}
