"""Compare two bitcheck trees: byte-identical data files; JSON files equal once the fields that
issue 29 removed (and provenance: code version, export time) are taken out, and the settings that moved are
read in this version's form (``MOVED``)."""
import hashlib, json, sys
from pathlib import Path

a, b = Path(sys.argv[1]), Path(sys.argv[2])
REMOVED = {"interrupt_outside_own", "mp_learning", "critic_next_action", "mp_update_every_steps",
           "ddqn_update_every_steps", "new_mp_exploration", "mp_replay", "share_transitions", "interrupt_on_novel",
           "novelty_termination", "novelty_k_steps", "initiation", "rel_fade_start_m", "rel_fade_end_m",
           "position_off_within_m", "position_on_beyond_m", "svc_c", "optimistic_margin", "optimistic_support",
           "k_steps", "optimistic", "newest_mps",
           # the seven timing fields, now three schedules
           "update_every_steps", "fallback_updates_per_step", "mp_updates_per_step", "ddqn_updates_per_step",
           "fallback_schedule", "mp_schedule", "ddqn_schedule"}
# Settings a change added, with the value that keeps the earlier behaviour: dropped where they hold it
# (issue 30's decision strategies: the paper's DDQN decision, no yielding; issue 41's one-step rows; issue 43's
# base learner of the MP agent's execution layer, a tagged setting: the fallback's and each MP's kind, DDPG's)
ADDED = {"decision": "ddqn", "interrupt_margin": None, "n_step": 1, "kind": "ddpg"}
# Settings a change moved, read in the new form on both sides (issue 43: one LearnSchedule for every learner):
# flat DDPG's and TD3's top-level fields -> their ``schedule``; the MP agent's schedules' ``every_steps``
MOVED = {"train_every_steps": ("schedule", "train_every_steps"), "gradient_steps": ("schedule", "gradient_steps")}
SCHEDULE_RENAMED = {"every_steps": "train_every_steps"}
# ... and the MP agent's decision-layer fields -> its decision's own settings (issue 43)
DECISION_MOVED = {"upper_epsilon": "epsilon", "upper_epsilon_after_new_mp": "epsilon_after_new_mp",
                  "ddqn_schedule": "schedule"}
PROVENANCE = {"run_code_version", "exported_by", "exported", "code_version", "files", "bytes", "run", "wall_time"}

def moved(o):
    """``o`` with the settings of ``MOVED`` where this version keeps them (a flat learner's config: it has
    ``ddpg`` or ``td3`` beside them)."""
    if isinstance(o, list):
        return [moved(v) for v in o]
    if not isinstance(o, dict):
        return o
    o = {k: moved(v) for k, v in o.items()}
    if "manager" in o and "decision" in o:  # an MP agent's config: its decision in the tagged form, with its settings
        d = {"kind": o["decision"]} if isinstance(o["decision"], str) else dict(o["decision"])
        for old, new in DECISION_MOVED.items():
            if old in o:
                d[new] = o.pop(old)
        if isinstance(d.get("schedule"), dict):
            d["schedule"] = {SCHEDULE_RENAMED.get(k, k): v for k, v in d["schedule"].items()}
        o["decision"] = d
    if ("ddpg" in o or "td3" in o) and any(k in o for k in MOVED):
        for old, (parent, new) in MOVED.items():
            if old in o:
                o[parent] = {**o.get(parent, {}), new: o.pop(old)}
    return o

def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items()
                if k not in REMOVED | PROVENANCE and not (k in ADDED and v == ADDED[k])}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o

def schedules(cfg):
    """The old timing fields or the new schedules as one comparable tuple."""
    if "fallback_schedule" in cfg:
        ddqn = cfg["ddqn_schedule"] if "ddqn_schedule" in cfg else cfg["decision"]["schedule"]
        f, m, d = ({SCHEDULE_RENAMED.get(k, k): v for k, v in s.items()}
                   for s in (cfg["fallback_schedule"], cfg["mp_schedule"], ddqn))
        return tuple(s[k] for s in (f, m, d) for k in ("train_every_steps", "gradient_steps"))
    e = cfg["update_every_steps"]
    return (e, cfg["fallback_updates_per_step"], cfg.get("mp_update_every_steps") or e, cfg["mp_updates_per_step"],
            cfg.get("ddqn_update_every_steps") or e, cfg["ddqn_updates_per_step"])

ok = True
files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file() and "/runs/" in str(p)
               and (p.name in ("metrics.csv", "probes.csv", "greedy_evals.csv", "mp_library.json") or p.parent.name == "policy"))
for rel in files:
    x, y = a / rel, b / rel
    if not y.exists():
        print("MISSING", rel); ok = False; continue
    if x.suffix == ".json":
        jx, jy = moved(json.loads(x.read_text())), moved(json.loads(y.read_text()))
        same = strip(jx) == strip(jy)
        if "config" in jx and isinstance(jx["config"], dict) and "manager" in jx["config"]:
            same = same and schedules(jx["config"]) == schedules(jy["config"])
        how = "equal without the removed fields and provenance" if same else "DIFFERENT"
        bytes_same = x.read_bytes() == y.read_bytes()
        print(f"{'OK ' if same else 'BAD'} {rel}: {'byte-identical' if bytes_same else how}")
    else:
        hx, hy = (hashlib.sha256(p.read_bytes()).hexdigest() for p in (x, y))
        same = hx == hy
        print(f"{'OK ' if same else 'BAD'} {rel}: {'byte-identical ' + hx[:16] if same else hx[:16] + ' != ' + hy[:16]}")
    ok = ok and same
print("ALL EQUAL" if ok else "DIFFERENCES FOUND")
sys.exit(0 if ok else 1)
