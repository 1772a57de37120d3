# Issue 41's screen, the combination of the two variants that came out promising on the direct stage's ten
# seeds (README, "The second combination"): flat DDPG with a LayerNorm after each hidden Linear of its critic
# AND an update after every env step. Judged against ddpg, and against layernorm and utd1 alone.
extends: screen-lane-change
agents:
  ddpg: {schedule: {train_every_steps: 1}, ddpg: {critic_layer_norm: true}}
