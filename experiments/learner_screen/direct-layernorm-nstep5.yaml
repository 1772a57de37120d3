# Issue 41's direct stage for the screen's combination (README, "The combination"; run only if it qualifies
# there): the direct profile with a LayerNorm in flat DDPG's critic and 5-step returns.
extends: direct
methods: [ddpg]
agents:
  ddpg: {n_step: 5, ddpg: {critic_layer_norm: true}}
