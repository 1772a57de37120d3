# Issue 41's screen, the third combination (README, "The third combination"): flat DDPG with a LayerNorm
# after each hidden Linear of its critic AND 10-step returns, the screen's two best levers. Everything else
# is Table I's DDPG. Judged against ddpg, and against layernorm and nstep10 alone (does each still add?).
extends: screen-lane-change
agents:
  ddpg: {n_step: 10, ddpg: {critic_layer_norm: true}}
