# Issue 41's screen, variant nobn: flat DDPG whose actor has no BatchNorm (agents.ddpg.ddpg.actor_batch_norm:
# false; the paper puts one after each hidden layer, III.C(2)). With BatchNorm the actor is trained on batch
# statistics and acts on running ones, so the policy that acts lags the one that learns.
extends: screen-lane-change
agents:
  ddpg: {ddpg: {actor_batch_norm: false}}
