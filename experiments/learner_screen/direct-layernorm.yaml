# Issue 41's direct stage for the screen's promising variant (experiments/learner_screen/README.md, "The
# direct stage"): the direct profile (the whole task from scratch, 1000 learning epochs, 200 evaluation
# epochs) with a LayerNorm in flat DDPG's critic. The baseline is the direct profile's own DDPG.
extends: direct
methods: [ddpg]
agents:
  ddpg: {ddpg: {critic_layer_norm: true}}
