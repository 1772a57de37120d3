"""compare.py after translating the BEFORE tree's saved settings into this version's form, for a change that
moves a setting (issue 43): issue 30's ``decision: critic`` with ``decision_margin: M`` is the tagged
``decision: {kind: critic, margin: M}`` (``decision: ddqn`` is ``{kind: ddqn}``), and the chain's dead
``ddpg`` settings (ChainConfig.ddpg, which never took effect) left. The translation is written here by hand,
not taken from hmp, so that it checks hmp's own (``hmp.hrl.agent_config.upgrade_saved_config``). The learn
schedule's moves of issue 43 (flat DDPG's and TD3's ``train_every_steps``/``gradient_steps`` into ``schedule``,
a schedule's ``every_steps`` renamed ``train_every_steps``) are read by ``compare.py`` itself (its ``MOVED``), so
that a plain ``compare.py`` of the flat runs sees them too.

usage: .venv/bin/python experiments/refactor_check/compare-translated.py BEFORE AFTER
"""
import json, shutil, subprocess, sys, tempfile
from pathlib import Path


def translate(o):
    if isinstance(o, list):
        return [translate(v) for v in o]
    if not isinstance(o, dict):
        return o
    o = {k: translate(v) for k, v in o.items()}
    if isinstance(o.get("decision"), str):
        kind = o["decision"]
        margin = o.pop("decision_margin", 0.0)
        o["decision"] = {"kind": kind, **({"margin": margin} if kind == "critic" else {})}
    if isinstance(o.get("chain"), dict):
        o["chain"].pop("ddpg", None)
    return o


before, after = Path(sys.argv[1]), Path(sys.argv[2])
with tempfile.TemporaryDirectory() as tmp:
    copy = Path(tmp) / "before"
    shutil.copytree(before, copy)
    for p in copy.rglob("*.json"):
        p.write_text(json.dumps(translate(json.loads(p.read_text())), indent=1))
    here = Path(__file__).resolve().parent
    sys.exit(subprocess.call([sys.executable, str(here / "compare.py"), str(copy), str(after)]))
