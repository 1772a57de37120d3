# Issue 41's direct stage for the screen's labelled hybrid demo-bc (experiments/learner_screen/README.md,
# "Demonstrations on the screen"): the direct profile (the whole task from scratch, 1000 learning epochs,
# 200 evaluation epochs) with flat DDPG shown 50 episodes of the causal rule at the stage's start.
extends: direct
methods: [ddpg]
agents:
  ddpg: {demo: {episodes: 50, cloning_weight: 0.4}}
