# Issue 41's screen, variant nstep5: flat DDPG with 5-step returns (credit for the outcome: the collision
# that teaches "yield" arrives seconds after the decision). Everything else is Table I's DDPG.
extends: screen-lane-change
agents:
  ddpg: {n_step: 5}
