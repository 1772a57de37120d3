# Issue 41's direct stage for the screen's variant pnoise (experiments/learner_screen/README.md, "pnoise on
# the screen"): the direct profile (the whole task from scratch, 1000 learning epochs, 200 evaluation epochs)
# with flat DDPG's epsilon-greedy over a perturbed actor (adaptive parameter noise on its output layer).
extends: direct
methods: [ddpg]
agents:
  ddpg: {param_noise: {enabled: true}}
