# The full profile, keeping the checkpoint at the end of every stage (ckpt-000400 ... ckpt-001600, ckpt-002600),
# which erasure_pilot.py starts from (ckpt-001600: the end of the offline stages). Keeping checkpoints changes
# nothing else: a run made with this profile has the metrics of a full-profile run of the same seed.
extends: full
keep_stage_checkpoints: true
