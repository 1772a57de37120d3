# Issue 41's screen, variant rscale: flat DDPG learning from rewards scaled by 0.1 (agents.ddpg.reward_scale),
# so that its critic's targets lie within about +-10 instead of +-100 (a collision is -100, eq. 12); the env's
# reward and every reported metric are unchanged.
extends: screen-lane-change
agents:
  ddpg: {reward_scale: 0.1}
