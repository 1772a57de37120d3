# Issue 41's screen, variant per: flat DDPG on prioritized replay (Schaul et al., ICLR 2016, proportional:
# alpha 0.6, beta 0.4 -> 1), beta reaching 1 at the stage's end (400 epochs of about 250 steps at 0.25
# updates a step: about 25,000 updates). Weighted updates take the autograd path.
extends: screen-lane-change
agents:
  ddpg: {prioritized: {enabled: true, beta_updates: 25000}}
