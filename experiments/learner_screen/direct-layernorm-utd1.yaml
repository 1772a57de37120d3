# Issue 41's direct stage for the second combination (README, "The second combination"), if it qualifies on the
# screen: the direct profile with a LayerNorm in flat DDPG's critic and an update after every env step.
extends: direct
methods: [ddpg]
agents:
  ddpg: {schedule: {train_every_steps: 1}, ddpg: {critic_layer_norm: true}}
