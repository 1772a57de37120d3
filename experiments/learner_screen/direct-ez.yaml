# Issue 41's direct stage for ez, if the screen sends it on (experiments/learner_screen/README.md, "ez on the
# screen"): the direct profile with flat DDPG exploring by ez-greedy.
extends: direct
methods: [ddpg]
agents:
  ddpg: {ez: {enabled: true}}
