# Issue 41's direct stage for batch256, if the screen sends it on (experiments/learner_screen/README.md,
# "batch256 on the screen"): the direct profile with flat DDPG learning from batches of 256.
extends: direct
methods: [ddpg]
agents:
  ddpg: {ddpg: {batch_size: 256}}
