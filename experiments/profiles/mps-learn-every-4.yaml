# The MP agent as the sweep of 2026-12-14 ran it: the paper's schedule on scenario v0 (v0.yaml), learning
# every 4 env steps, as flat DDPG does. hmp's default is now 8 (HierarchicalConfig's fallback_ and mp_schedule, the DDQN decision's schedule), which
# makes `make reproduce-table2` fit 3 h; experiments/results/README.md compares the two.
# `hmp reproduce --profile mps-learn-every-4` writes to experiments/results/mps-learn-every-4/.
extends: v0
methods: [mps]
agents:
  mps:
    fallback_schedule: {train_every_steps: 4}
    mp_schedule: {train_every_steps: 4}
    decision: {schedule: {train_every_steps: 4}}
