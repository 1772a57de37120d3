# Issue 41's screen, variant nstep10: flat DDPG with 10-step returns (1.0 s of the 0.1 s steps; README,
# "The credit horizon"). Everything else is Table I's DDPG.
extends: screen-lane-change
agents:
  ddpg: {n_step: 10}
