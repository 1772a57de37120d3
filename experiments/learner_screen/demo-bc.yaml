# Issue 41's screen, variant demo-bc (a labelled hybrid: it is shown how to drive): demo-buffer plus the
# Q-filtered cloning term of Nair et al. (ICRA 2018) on the demonstration rows, weighted as TD3+BC does
# (0.4 = its alpha of 2.5; hmp.baselines.demonstrations).
extends: screen-lane-change
agents:
  ddpg: {demo: {episodes: 50, cloning_weight: 0.4}}
