# Issue 41's direct stage for rscale, if the screen sends it on (experiments/learner_screen/README.md,
# "rscale on the screen"): the direct profile with flat DDPG learning from rewards scaled by 0.1.
extends: direct
methods: [ddpg]
agents:
  ddpg: {reward_scale: 0.1}
