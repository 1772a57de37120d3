# The best MP-manager variant of the pilots (issue 12; experiments/results/pilots/README.md, variant
# `rest-grow-shared-critic-4`) through the paper's schedule on scenario v1 (full.yaml), 5 seeds:
# every MP's actor ascends the fallback's critic, which learns on every step; every layer learns every 4 env
# steps (flat DDPG's rate); after each new MP the novelty test rests 80 episodes, and uncovered states near a
# novelty MP's positives grow it instead of starting another. hmp's defaults are unchanged: in the pilots
# this variant took about twice the time of the default MP agent and stayed behind flat DDPG.
# The greedy checkpoint evaluations of the test stage come from full.yaml (40 episodes after every 100 test epochs).
# `hmp reproduce --profile mps-shared-critic` writes to experiments/results/mps-shared-critic/.
extends: full
methods: [mps]
agents:
  mps:
    mp_critic: fallback
    fallback_update_mode: always
    fallback_schedule: {train_every_steps: 4}   # every layer learns every 4 env steps (flat DDPG's rate)
    mp_schedule: {train_every_steps: 4}
    decision: {schedule: {train_every_steps: 4}}   # the DDQN's, the decision layer's own setting
    manager: {novelty_cooldown_episodes: 80, grow_radius: 2.0}
