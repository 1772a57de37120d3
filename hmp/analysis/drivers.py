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
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from hmp.env.layout import build_layout
from hmp.env.scenario import load_scenario
from hmp.paths import resolve_stored
from hmp.replay.episode import EpisodeRecord
from hmp.replay.run_episodes import eval_episode_files
from hmp.sumo import RoadNetwork

__all__ = ["driver_shares", "drivers_markdown", "figure_route_drivers", "library_summary", "library_markdown",
           "mp_libraries", "zone_bounds", "zone_usage", "zone_usage_markdown"]

COLUMNS = ["method", "seed", "episode", "outcome", "steps", "fallback_steps", "vehicle_steps", "fallback_vehicle_steps",
           "last_driver"]


def _mp_runs(runs: list[Path]) -> list[tuple[Path, dict]]:
    """``(run, config)`` of the ``mps`` runs among ``runs``, in their order."""
    out = []
    for r in runs:
        cfg = json.loads((r / "config.json").read_text())
        if cfg["method"] == "mps":
            out.append((r, cfg))
    return out


@lru_cache(maxsize=256)
def _load(path: Path, mtime_ns: int, size: int) -> EpisodeRecord:
    """One recorded episode, cached by path, modification time and size (``hmp table`` reads each one for
    the drivers, the zones and the route figure; a rewritten file is read again)."""
    return EpisodeRecord.load(path)


def _eval_episodes(run: Path) -> list[tuple[Path, EpisodeRecord]]:
    out = []
    for f in eval_episode_files(run):
        st = f.stat()
        out.append((f, _load(f, st.st_mtime_ns, st.st_size)))
    return out


def driver_shares(runs: list[Path]) -> pd.DataFrame:
    """One row per recorded episode of the ``mps`` runs among ``runs`` (columns: :data:`COLUMNS`)."""
    rows = []
    for r, cfg in _mp_runs(runs):
        for f, ep in _eval_episodes(r):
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


ZONE_COLUMNS = ["method", "seed", "zone_index", "zone", "driver", "steps", "share"]
AFTER_ZONES = "after_zones"  # from the last zone's end to the goal


def zone_bounds(scenario_file: str) -> list[tuple[str, float]]:
    """``[(zone, end progress m), ...]`` along the host's route, in route order: each subtask's zone runs
    from the previous zone's end (or the start) to its own end."""
    sc = load_scenario(resolve_stored(scenario_file))
    layout = build_layout(sc, RoadNetwork(sc.net_file))
    return sorted(((st.spec.name, st.zone_end_m - layout.start_m) for st in layout.subtasks), key=lambda z: z[1])


def zone_usage(runs: list[Path]) -> pd.DataFrame:
    """Per ``mps`` run and zone of the route: which driver (``MP <id>`` or ``fallback``) drove which share
    of the zone's steps, over the run's recorded evaluation episodes (columns :data:`ZONE_COLUMNS`)."""
    rows, bounds_of = [], {}
    for r, cfg in _mp_runs(runs):
        counts: dict[tuple[str, str], int] = {}
        for _, ep in _eval_episodes(r):
            if ep.scenario_file not in bounds_of:
                bounds_of[ep.scenario_file] = zone_bounds(ep.scenario_file)
            bounds = bounds_of[ep.scenario_file]
            ends = np.array([b for _, b in bounds])
            names = [n for n, _ in bounds] + [AFTER_ZONES]
            zone = np.searchsorted(ends, np.asarray(ep.info["progress_m"], float), side="right")
            for z, m in zip(zone, np.asarray(ep.mp)):
                key = (int(z), names[int(z)], "fallback" if m == -1 else f"MP {int(m)}")
                counts[key] = counts.get(key, 0) + 1
        totals: dict[int, int] = {}
        for (zi, _, _), n in counts.items():
            totals[zi] = totals.get(zi, 0) + n
        for (zi, z, drv), n in sorted(counts.items()):
            rows.append({"method": "mps", "seed": int(cfg["seed"]), "zone_index": zi, "zone": z, "driver": drv,
                         "steps": n, "share": n / totals[zi]})
    return pd.DataFrame(rows, columns=ZONE_COLUMNS)


def zone_usage_markdown(z: pd.DataFrame, library: dict[int, dict[int, dict]] | None = None, provenance: str = "") -> str:
    """Per run and zone, the drivers by share of steps (an MP's creation stage from ``library[seed][id]``
    when given: the committed ``mp_library.json``)."""
    lines = ["## Which MP drove each zone of the route (recorded evaluation episodes)", "",
             "| seed | zone | steps | drivers (share of the zone's steps) |", "|---|---|---|---|"]
    for (seed, _, zone), g in z.groupby(["seed", "zone_index", "zone"]):
        parts = []
        for r in g.sort_values("share", ascending=False).itertuples():
            label = r.driver
            if library and r.driver.startswith("MP "):
                info = library.get(int(seed), {}).get(int(r.driver.split()[1]))
                if info:
                    label += f" ({info.get('kind', '')}, {info.get('stage', '')})"
            parts.append(f"{label} {r.share:.0%}")
        lines.append(f"| {seed} | {zone} | {int(g['steps'].sum())} | " + ", ".join(parts) + " |")
    if provenance:
        lines += ["", provenance]
    return "\n".join(lines) + "\n"


def figure_route_drivers(runs: list[Path], path: Path, max_runs: int = 5) -> Path | None:
    """The host's path in the recorded evaluation episodes of up to ``max_runs`` MP runs, coloured by the MP
    that drove each step (grey: the fallback); one panel per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mp_runs = _mp_runs(runs)[:max_runs]
    if not mp_runs:
        return None
    fig, axes = plt.subplots(1, len(mp_runs), figsize=(max(5.0, 3.6 * len(mp_runs)), 3.8), squeeze=False)
    cmap = plt.get_cmap("tab20")
    for ax, (r, cfg) in zip(axes[0], mp_runs):
        seen = set()
        for _, ep in _eval_episodes(r):
            xy = ep.pose("host", ("x_m", "y_m"))[1:]
            mp = np.asarray(ep.mp)
            for m in np.unique(mp):
                sel = mp == m
                label = None if m in seen else ("fallback" if m == -1 else f"MP {int(m)}")
                seen.add(m)
                ax.scatter(xy[sel, 0], xy[sel, 1], s=2, color="0.6" if m == -1 else cmap(int(m) % 20), label=label)
        ax.set(title=f"MPs, seed {cfg['seed']}", xlabel="x (m)", ylabel="y (m)", aspect="equal")
        ax.legend(fontsize=6, markerscale=4, loc="lower left")
    fig.suptitle("Who drives the route in evaluation (recorded episodes)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


LIBRARY_COLUMNS = ["seed", "n_mps", "max_mps", "full_at_epoch", "by_stage"]


def mp_libraries(runs: list[Path]) -> list[tuple[dict, dict]]:
    """``(config, library description)`` of each ``mps`` run among ``runs`` that has an ``mp_library.json``
    (the library without weights that a finished run writes)."""
    out = []
    for r, cfg in _mp_runs(runs):
        f = r / "mp_library.json"
        if f.is_file():
            out.append((cfg, json.loads(f.read_text())))
    return out


def library_summary(libraries: list[tuple[dict, dict]]) -> pd.DataFrame:
    """Per run of ``libraries`` (:func:`mp_libraries`): its MPs, the cap (``max_mps``), the epoch at which
    the library was full (NaN: never) and how many MPs each stage created, by kind (columns
    :data:`LIBRARY_COLUMNS`; ``by_stage`` as ``"stage: n kind, ..."``)."""
    rows = []
    for cfg, desc in libraries:
        cap = int(cfg.get("agent_config", {}).get("manager", {}).get("max_mps", 0)) or None
        added = [e for e in desc.get("events", []) if e.get("event") == "added"]
        full = next((e["epoch"] for k, e in enumerate(added, 1) if cap is not None and k >= cap), np.nan)
        counts: dict[tuple[str, str], int] = {}
        for m in desc["mps"]:
            key = (str(m.get("stage", "")), str(m.get("kind", "")))
            counts[key] = counts.get(key, 0) + 1
        by_stage = ", ".join(f"{st}: {n} {kind}" for (st, kind), n in counts.items())
        rows.append({"seed": int(cfg["seed"]), "n_mps": len(desc["mps"]), "max_mps": cap, "full_at_epoch": full,
                     "by_stage": by_stage})
    return pd.DataFrame(rows, columns=LIBRARY_COLUMNS).sort_values("seed", ignore_index=True)


def library_markdown(lib: pd.DataFrame) -> str:
    lines = ["## The MP libraries at the end of each run (`mp_library.json`)", "",
             "| seed | MPs | cap | library full at epoch | MPs created, by stage and kind |", "|---|---|---|---|---|"]
    for r in lib.itertuples():
        full = "never" if pd.isna(r.full_at_epoch) else f"{int(r.full_at_epoch)}"
        cap = "–" if pd.isna(r.max_mps) else f"{int(r.max_mps)}"
        lines.append(f"| {r.seed} | {r.n_mps} | {cap} | {full} | {r.by_stage} |")
    return "\n".join(lines) + "\n"
