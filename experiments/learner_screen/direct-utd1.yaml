# Issue 41's direct stage for the screen's promising variant utd1 (experiments/learner_screen/README.md, "The
# direct stage" and "utd1 on the direct stage"): the direct profile (the whole task from scratch, 1000 learning
# epochs, 200 evaluation epochs) with flat DDPG updating after every env step instead of every 4th.
extends: direct
methods: [ddpg]
agents:
  ddpg: {schedule: {train_every_steps: 1}}
