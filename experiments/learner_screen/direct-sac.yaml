# Issue 41's direct stage for sac, if the screen sends it on (experiments/learner_screen/README.md, "SAC on
# the screen"): the direct profile with flat SAC at its defaults (hmp.baselines.flat_sac).
extends: direct
methods: [sac]
