# Issue 41's screen, variant batch256: flat DDPG learning from batches of 256 transitions (Stable-Baselines3's
# DDPG and TD3 default) instead of Table I's 64, at hmp's one update per 4 env steps: four times the data per
# update, so each update sees about four times as many of the rare rows where a cut-in set off.
extends: screen-lane-change
agents:
  ddpg: {ddpg: {batch_size: 256}}
