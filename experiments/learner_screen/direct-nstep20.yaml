# Issue 41's direct stage for the screen's variant nstep20 (experiments/learner_screen/README.md, "The credit
# horizon"): the direct profile (the whole task from scratch, 1000 learning epochs, 200 evaluation epochs)
# with flat DDPG's 20-step returns.
extends: direct
methods: [ddpg]
agents:
  ddpg: {n_step: 20}
