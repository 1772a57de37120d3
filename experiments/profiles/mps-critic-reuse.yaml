# Critic-guided reuse (issue 30, design 1, without its behaviour-cloning term yet): the pilots' best MP
# agent (mps-shared-critic.yaml: every MP's actor ascends the fallback's critic, which learns on every step,
# every layer every 4 env steps, the novelty rest and growth), with one change: when nothing runs, the
# candidates are the fallback and every available MP, and the one whose greedy action the fallback's
# critic values highest drives (HierarchicalConfig.decision, kind critic; hmp.hrl.deciders). An MP is
# used only where the critic values it above the fallback, never forced. Its pilots
# (experiments/pilots/mp_pilot.py critic-reuse, 10 paired seeds) are level with flat DDPG on the test stage
# and behind it on the greedy probes (pilots README), so the issue's rule gives it no full run yet.
# `hmp reproduce --profile mps-critic-reuse` writes to experiments/results/mps-critic-reuse/.
extends: mps-shared-critic
agents:
  mps:
    mp_critic: fallback
    fallback_update_mode: always
    fallback_schedule: {train_every_steps: 4}
    mp_schedule: {train_every_steps: 4}
    manager: {novelty_cooldown_episodes: 80, grow_radius: 2.0}
    decision: {kind: critic, schedule: {train_every_steps: 4}}   # the decision layer's schedule is its own
