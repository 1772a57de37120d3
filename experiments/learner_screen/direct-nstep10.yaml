# Issue 41's direct stage for the screen's variant nstep10 (experiments/learner_screen/README.md, "The credit
# horizon"): the direct profile (the whole task from scratch, 1000 learning epochs, 200 evaluation epochs)
# with flat DDPG's 10-step returns.
extends: direct
methods: [ddpg]
agents:
  ddpg: {n_step: 10}
