# Issue 41's screen, variant demo-buffer (a labelled hybrid: it is shown how to drive): flat DDPG with 50
# episodes of the causal rule that sees the nearest vehicle (hmp.baselines.demonstrations) in a buffer of
# their own, 32 of their rows added to each update's 64. No cloning term: the critic and the policy
# gradient learn from the rule's data as from their own. Does the data the learner never gathers close the gap?
extends: screen-lane-change
agents:
  ddpg: {demo: {episodes: 50}}
