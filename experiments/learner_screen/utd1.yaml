# Issue 41's screen, variant utd1: flat DDPG updating after every env step (1 update per step, as
# Stable-Baselines3's DDPG and TD3 do) instead of hmp's 1 per 4. Batch 64 (Table I). About 3x the cost.
extends: screen-lane-change
agents:
  ddpg: {schedule: {train_every_steps: 1}}
