# Issue 41's screen, variant pnoise: flat DDPG's epsilon-greedy over a perturbed actor (adaptive parameter
# noise, Plappert et al., ICLR 2018; hmp.rl.exploration.ParamNoise): one perturbation of the actor's Linear
# weights per episode, so a deviation (a slower approach, say) lasts the whole episode; its scale adapted
# towards an action distance of 0.2. Epsilon's uniform actions and schedule as DDPG's.
extends: screen-lane-change
agents:
  ddpg: {param_noise: {enabled: true}}
