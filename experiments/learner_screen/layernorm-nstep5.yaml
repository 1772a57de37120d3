# Issue 41's screen, the combination of the screen's two promising variants (README, "The combination"):
# flat DDPG with a LayerNorm after each hidden Linear of its critic AND 5-step returns. Everything else is
# Table I's DDPG. Judged against ddpg, and against layernorm and nstep5 alone (does each still add?).
extends: screen-lane-change
agents:
  ddpg: {n_step: 5, ddpg: {critic_layer_norm: true}}
