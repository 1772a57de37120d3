# The learner screen of issue 41 (experiments/learner_screen/README.md): the lane-change subtask's stage
# alone, from scratch. The lane change is where the learners stand furthest from the ceiling (full's
# failures.md: DDPG reaches the goal in 54% of its evaluation episodes where the cut-in vehicle sets off,
# the ceiling in about 91%), and one stage of 400 epochs is a seventh of a full run. The env seeds are
# shifted by full's stage 0, so the 400 epochs are full's stage1_lane_change episodes. The greedy probes
# after the stage (50 episodes of each task, the lane change's vehicle set to move) are the screen's
# second reading. No evaluation epochs: the screen never looks at them.
extends: full
seeds: 6                      # issue 41: at least 6 paired seeds to screen
methods: [ddpg]
epoch_seed_offset: 400        # = full's stage0_empty
greedy_evals: null
stages:
  - {name: stage1_lane_change, epochs: 400, learn: true, presence: {lane_change: 1.0, left_turn: 0.0, u_turn: 0.0}}
