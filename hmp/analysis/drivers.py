"""Who drove the hierarchical agent's recorded evaluation episodes: a motion primitive or the fallback
(the global DDPG that drives wherever no MP is available, :mod:`hmp.hrl.agent`).

From the episode files only (:class:`hmp.replay.episode.EpisodeRecord`): per episode, its steps, the
steps driven by the fallback (``mp == -1``), the steps in which a real vehicle was the nearest one
(``info["nearest"]`` non-empty; an empty road shows the virtual vehicle) and the fallback's steps among
those, and who drove the last step (``"fallback"`` or ``"MP <id>"``: in a collision episode, who
collided). A hierarchical agent whose MPs cover the subtask situations drives them with MPs; one whose
fallback drives them is, there, a flat DDPG.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from hmp.experiments.rundir import eval_episode_files
from hmp.replay.episode import EpisodeRecord

__all__ = ["driver_shares", "drivers_markdown"]

COLUMNS = ["method", "seed", "episode", "outcome", "steps", "fallback_steps", "vehicle_steps", "fallback_vehicle_steps",
           "last_driver"]


def driver_shares(runs: list[Path]) -> pd.DataFrame:
    """One row per recorded episode of the ``mps`` runs among ``runs`` (columns: :data:`COLUMNS`)."""
    rows = []
    for r in runs:
        cfg = json.loads((r / "config.json").read_text())
        if cfg["method"] != "mps":
            continue
        for f in eval_episode_files(r):
            ep = EpisodeRecord.load(f)
            mp = np.asarray(ep.mp)
            fallback = mp == -1
            nearest = ep.info.get("nearest")
            vehicle = (np.zeros(ep.n_steps, bool) if nearest is None
                       else np.array([str(n) != "" for n in nearest], dtype=bool))
            rows.append({"method": "mps", "seed": int(cfg["seed"]), "episode": f.stem, "outcome": ep.outcome(),
                         "steps": ep.n_steps, "fallback_steps": int(fallback.sum()),
                         "vehicle_steps": int(vehicle.sum()), "fallback_vehicle_steps": int((fallback & vehicle).sum()),
                         "last_driver": "" if not len(mp) else "fallback" if mp[-1] == -1 else f"MP {int(mp[-1])}"})
    return pd.DataFrame(rows, columns=COLUMNS)


def drivers_markdown(d: pd.DataFrame, provenance: str = "") -> str:
    lines = ["## Who drove the recorded MP evaluation episodes", "",
             "| episode | outcome | steps | fallback drove | steps with a real vehicle nearest | fallback drove of those "
             "| last step driven by |",
             "|---|---|---|---|---|---|---|"]
    for r in d.itertuples():
        share = f"{r.fallback_vehicle_steps / r.vehicle_steps:.0%}" if r.vehicle_steps else "–"
        lines.append(f"| {r.episode} | {r.outcome} | {r.steps} | {r.fallback_steps / r.steps:.0%} | {r.vehicle_steps} | "
                     f"{share} | {r.last_driver} |")
    if len(d):
        tot, veh = d["steps"].sum(), d["vehicle_steps"].sum()
        lines += ["", f"All {len(d)} episodes: the fallback drove {d['fallback_steps'].sum() / tot:.0%} of {tot} steps, "
                  f"and {d['fallback_vehicle_steps'].sum() / veh:.0%} of the {veh} steps with a real vehicle nearest."
                  if veh else f"All {len(d)} episodes: the fallback drove {d['fallback_steps'].sum() / tot:.0%} of {tot} steps."]
        crashes = d[d["outcome"] == "collision"]
        if len(crashes):
            lines.append(f"Collisions: {len(crashes)} of {len(d)} episodes; the fallback drove the colliding step in "
                         f"{int((crashes['last_driver'] == 'fallback').sum())} of them.")
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"
