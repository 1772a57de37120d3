# Issue 41's screen, variant sac: flat SAC (hmp.baselines.flat_sac; Haarnoja et al., 2018, the temperature
# learned towards an entropy of -1) in place of flat DDPG, at Table I's sizes, rates and batch and hmp's
# schedule (one update per 4 env steps), so that only the learner changes. It explores by sampling its
# policy (no epsilon); the screen's statistic counts those exploring epochs, as it counts DDPG's.
extends: screen-lane-change
methods: [sac]
