# Issue 41's screen, variant layernorm: flat DDPG whose critic has a LayerNorm after each hidden Linear
# (stability; DroQ, Hiraoka et al. 2022; Ball et al. 2023). Updated by the autograd path.
extends: screen-lane-change
agents:
  ddpg: {ddpg: {critic_layer_norm: true}}
