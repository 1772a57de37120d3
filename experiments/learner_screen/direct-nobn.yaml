# Issue 41's direct stage for nobn, if the screen sends it on (experiments/learner_screen/README.md, "nobn on
# the screen"): the direct profile with flat DDPG's actor without BatchNorm.
extends: direct
methods: [ddpg]
agents:
  ddpg: {ddpg: {actor_batch_norm: false}}
