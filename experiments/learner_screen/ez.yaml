# Issue 41's screen, variant ez: flat DDPG exploring by ez-greedy (hmp.rl.exploration.EZGreedy; Dabney et al.,
# ICLR 2021) instead of one-step epsilon-greedy: each exploring action (started with DDPG's epsilon schedule's
# probability) is held for n steps, p(n) ~ n^-2 on 1..10 (up to one second), so that exploring brakes and
# throttles last long enough to change how the host meets a vehicle that sets off.
extends: screen-lane-change
agents:
  ddpg: {ez: {enabled: true}}
