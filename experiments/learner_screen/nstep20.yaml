# Issue 41's screen, variant nstep20: flat DDPG with 20-step returns (2.0 s of the 0.1 s steps; README,
# "The credit horizon"). Everything else is Table I's DDPG.
extends: screen-lane-change
agents:
  ddpg: {n_step: 20}
