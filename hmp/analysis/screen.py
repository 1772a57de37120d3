"""The learner screen's table (issue 41; ``experiments/learner_screen/README.md`` fixes its rule): each
variant of the base learner against the baseline on paired seeds, judged on one learning stage.

Layout: ``ROOT/<variant>/runs/<method>/seed<N>/`` (one method per variant; the baseline is the variant
named ``baseline``, default ``ddpg``). Per run:

- ``goal``: the goal rate over every epoch of ``stage`` in ``metrics.csv`` (the deciding statistic);
- ``goal_moved``: the same over the epochs where the stage's subtask vehicle moved (``subtask`` None: any
  subtask's vehicle);
- ``probe_goal``: the greedy probe of ``probe`` after ``stage`` (``probes.csv``; None: every probe task's);
- ``minutes``: the run's wall time (``timing.csv`` and ``probe_timing.csv``), on ``machine`` (config.json).

Per variant: the means over its seeds, and on the seeds it shares with the baseline the mean gain in
``goal`` and P(improvement) with its 95% interval (:func:`hmp.analysis.stats.paired_improvement`), with the
README's verdict: ``passes`` (the interval's lower end above 0.5), ``promising`` (P > 0.5 and a positive
mean gain) or ``no gain``.

The combination (:func:`write_combination`, the README's "The combination"): a variant made of several
against the baseline and against each part alone, on the same statistic; a part *adds* where the combination
beats the variant without it (P > 0.5 and a positive mean gain), *decisively* where the interval's lower end
is above 0.5.

The failure decomposition (:func:`write_failures`, issue 41's "which situations the variant fixes"): per
variant, the stage's epochs split by whether the subtask's vehicle moved, with the goal, collision and
time-out rate of each part (each seed's rate, then the mean over seeds), and the share of epochs where it moved.

The direct stage (:func:`write_direct`, the README's "The direct stage") reads the same on the direct
profile's ``test`` stage: ``ROOT/direct/<variant>/runs/...`` against the direct profile's own DDPG runs.
"""

from __future__ import annotations

from pathlib import Path

import json

import numpy as np
import pandas as pd

from hmp.analysis.durations import machine_of
from hmp.analysis.stats import interval, paired_improvement
from hmp.analysis.table import NoRunsError, find_runs
from hmp.paths import repo_relative

__all__ = ["run_scores", "screen_table", "screen_markdown", "write_screen", "write_direct", "failure_table",
           "failure_markdown", "write_failures", "combination_table",
           "combination_markdown", "write_combination", "budget_table", "budget_markdown", "write_budget", "STAGE",
           "PROBE", "DIRECT_STAGE"]

STAGE, PROBE, SUBTASK = "stage1_lane_change", "lane_change", "lane_change"
DIRECT_STAGE = "test"  # the direct profile's learning stage


def run_scores(run: Path, stage: str = STAGE, probe: str | None = PROBE, subtask: str | None = SUBTASK) -> dict:
    """One finished run's readings (module docstring); ``ValueError`` naming the file if ``stage`` is absent."""
    m = pd.read_csv(run / "metrics.csv")
    st = m[m["stage"] == stage]
    if st.empty:
        raise ValueError(f"{run / 'metrics.csv'}: no epochs of stage {stage!r}")
    moved_cols = [c for c in st.columns if c.endswith("_moved")] if subtask is None else [f"{subtask}_moved"]
    moved = st[(st[moved_cols] == 1).any(axis=1)]
    p = pd.read_csv(run / "probes.csv") if (run / "probes.csv").is_file() else pd.DataFrame()
    if len(p):
        p = p[p["after_stage"] == stage]
    pr = p[p["probe"] == probe] if len(p) and probe is not None else p
    wall = pd.read_csv(run / "timing.csv")["wall_s"].sum()
    if (run / "probe_timing.csv").is_file():
        wall += pd.read_csv(run / "probe_timing.csv")["wall_s"].sum()
    return {"seed": int(run.name.removeprefix("seed")), "epochs": len(st), "goal": float(st["goal"].mean()),
            "goal_moved": float(moved["goal"].mean()) if len(moved) else np.nan,
            "probe_goal": float(pr["goal"].mean()) if len(pr) else np.nan, "minutes": float(wall) / 60.0,
            "machine": machine_of(json.loads((run / "config.json").read_text()))}


def _variant_rows(variant: str, runs_dir: Path, method: str | None = None, **kw) -> list[dict]:
    """The readings of ``variant``'s finished runs under ``runs_dir`` (only ``method``'s where given)."""
    try:
        runs = find_runs(runs_dir, finished_only=True)
    except NoRunsError:  # a variant whose first runs are still going
        return []
    return [{"variant": variant, "method": run.parent.name, **run_scores(run, **kw)}
            for run in runs if method is None or run.parent.name == method]


def per_seed(root: Path, **kw) -> pd.DataFrame:
    """``variant, method, seed, goal, goal_moved, probe_goal, minutes, machine`` of every finished run under ``root``
    (a variant with none finished yet is left out)."""
    rows = []
    for vdir in _variant_dirs(root):
        rows += _variant_rows(vdir.name, vdir / "runs", **kw)
    return pd.DataFrame(rows)


def _variant_dirs(root: Path) -> list[Path]:
    """The variants' folders under ``root``: each one holding a ``runs/`` folder, by name."""
    return sorted(p for p in Path(root).iterdir() if (p / "runs").is_dir())


VERDICTS = ("passes", "promising", "no gain")  # the screen's rule, a variant against the baseline
ADDS = ("adds decisively", "adds", "does not add")  # the same rule, a part inside a combination


def _verdict(p: float, low: float, gain: float, words: tuple[str, str, str] = VERDICTS) -> str:
    """The README's rule: the interval's lower end above 0.5, else P > 0.5 with a positive mean gain, else
    neither (``words`` names the three)."""
    if np.isnan(p):
        return "no paired seeds"
    if low > 0.5:
        return words[0]
    return words[1] if p > 0.5 and gain > 0 else words[2]


def screen_table(seeds: pd.DataFrame, baseline: str = "ddpg") -> pd.DataFrame:
    """One row per variant (the baseline first): means over its seeds and the paired comparison on ``goal``."""
    if seeds.empty or baseline not in set(seeds["variant"]):
        raise ValueError(f"no finished runs of the baseline {baseline!r}")
    base = seeds[seeds["variant"] == baseline].set_index("seed")
    rows = []
    order = [baseline] + sorted(set(seeds["variant"]) - {baseline})
    for v in order:
        d = seeds[seeds["variant"] == v].set_index("seed")
        row = {"variant": v, "seeds": len(d), **{c: float(d[c].mean()) for c in ("goal", "goal_moved", "probe_goal",
                                                                                   "minutes")}}
        if v != baseline:
            shared = sorted(set(d.index) & set(base.index))
            x, y = d.loc[shared, "goal"].to_numpy(), base.loc[shared, "goal"].to_numpy()
            imp = paired_improvement(x, y)
            gain = float(np.mean(x - y)) if shared else np.nan
            row.update(paired_seeds=len(shared), gain=gain, p_improvement=imp.p, p_low=imp.low, p_high=imp.high,
                       verdict=_verdict(imp.p, imp.low, gain))
        rows.append(row)
    return pd.DataFrame(rows)


def _pct(x: float) -> str:
    return "-" if np.isnan(x) else f"{100 * x:.1f}%"


def screen_markdown(table: pd.DataFrame, baseline: str = "ddpg", goal_label: str = "stage goal") -> str:
    lines = [f"| variant | seeds | {goal_label} | goal where the vehicle moved | greedy probe | min per run | gain vs "
             f"{baseline} | P(improvement) [95% CI] | verdict |", "|---|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        if r.variant == baseline:
            cmp_ = "(baseline) | | "
        else:
            cmp_ = (f"{100 * r.gain:+.1f} pts | {r.p_improvement:.2f} [{r.p_low:.2f}, {r.p_high:.2f}] on "
                    f"{int(r.paired_seeds)} | {r.verdict}")
        lines.append(f"| {r.variant} | {r.seeds} | {_pct(r.goal)} | {_pct(r.goal_moved)} | {_pct(r.probe_goal)} | "
                     f"{r.minutes:.1f} | {cmp_} |")
    return "\n".join(lines) + "\n"


def write_screen(root: Path, baseline: str = "ddpg") -> pd.DataFrame:
    """``screen.md``, ``screen.csv`` and ``screen_seeds.csv`` in ``root`` from its finished runs."""
    root = Path(root)
    seeds = per_seed(root)
    table = screen_table(seeds, baseline)
    head = ("## Learner screen: the lane-change stage alone, 400 learning epochs from scratch (issue 41)\n\n"
            "Rule (fixed before the variants ran, `experiments/learner_screen/README.md`): the stage's goal rate over "
            f"all its epochs, each variant against `{baseline}` on paired seeds. Built by "
            "`python experiments/learner_screen.py table` from the runs under `experiments/results/learner_screen/`"
            f"; minutes are wall time on {_machines(seeds)}.\n\n")
    _write(root, "screen", seeds, table, head + screen_markdown(table, baseline))
    return table


def _machines(seeds: pd.DataFrame) -> str:
    return ", ".join(sorted(set(seeds["machine"])))


def _write(root: Path, name: str, seeds: pd.DataFrame, table: pd.DataFrame, markdown: str) -> None:
    """``<name>_seeds.csv``, ``<name>.csv`` and ``<name>.md`` in ``root``."""
    seeds.to_csv(root / f"{name}_seeds.csv", index=False, float_format="%.6f")
    table.to_csv(root / f"{name}.csv", index=False, float_format="%.6f")
    (root / f"{name}.md").write_text(markdown)


def write_direct(root: Path, baseline_runs: Path, baseline: str = "ddpg") -> pd.DataFrame:
    """``direct.md``, ``direct.csv`` and ``direct_seeds.csv`` in ``root`` (``ROOT/direct``): the variants under
    ``root`` against ``baseline``'s finished runs in ``baseline_runs`` (the direct profile's), on the ``test``
    stage, the movers of any subtask and every probe task."""
    root = Path(root)
    kw = {"stage": DIRECT_STAGE, "probe": None, "subtask": None}
    seeds = pd.DataFrame(_variant_rows(baseline, Path(baseline_runs), method=baseline, **kw)
                         + per_seed(root, **kw).to_dict("records"))
    table = screen_table(seeds, baseline)
    head = ("## Learner screen, the direct stage: the whole task from scratch, 1000 learning epochs (issue 41)\n\n"
            "Rule (fixed before its runs, `experiments/learner_screen/README.md`, \"The direct stage\"): the test "
            f"stage's goal rate over all its epochs, each variant against the direct profile's `{baseline}` on "
            "paired seeds; the movers column counts epochs where any subtask's vehicle moved, the probe column "
            "is the mean over the four probe tasks. Built by `python experiments/learner_screen.py table`; "
            f"minutes are wall time on {_machines(seeds)}.\n\n")
    _write(root, "direct", seeds, table, head + screen_markdown(table, baseline, goal_label="test-stage goal"))
    return table


def _outcomes(run: Path, stage: str, subtask: str) -> dict:
    """One run's stage epochs split by ``<subtask>_moved``: each part's goal, collision and time-out rate."""
    m = pd.read_csv(run / "metrics.csv")
    st = m[m["stage"] == stage]
    out = {"seed": int(run.name.removeprefix("seed")), "moved_share": float((st[f"{subtask}_moved"] == 1).mean())}
    for part, rows in (("moved", st[st[f"{subtask}_moved"] == 1]), ("stayed", st[st[f"{subtask}_moved"] != 1])):
        for outcome in ("goal", "collision", "timeout"):
            out[f"{part}_{outcome}"] = float(rows[outcome].mean()) if len(rows) else np.nan
    return out


def failure_table(root: Path, stage: str = STAGE, subtask: str = SUBTASK) -> pd.DataFrame:
    """Per variant under ``root`` (finished runs): ``seeds``, ``moved_share`` and the ``moved_``/``stayed_``
    goal, collision and time-out rates, each the mean over seeds of each seed's rate."""
    rows = []
    for vdir in _variant_dirs(root):
        try:
            runs = find_runs(vdir / "runs", finished_only=True)
        except NoRunsError:
            continue
        per = pd.DataFrame([_outcomes(r, stage, subtask) for r in runs])
        rows.append({"variant": vdir.name, "seeds": len(per), **per.drop(columns="seed").mean().to_dict()})
    return pd.DataFrame(rows)


def failure_markdown(table: pd.DataFrame, baseline: str = "ddpg") -> str:
    lines = ["| variant | seeds | epochs where it moved | moved: goal | moved: collision | moved: time-out | "
             "stayed: goal | stayed: collision | stayed: time-out |", "|---|---|---|---|---|---|---|---|---|"]
    order = [baseline] + sorted(set(table["variant"]) - {baseline})
    for r in table.set_index("variant").loc[[v for v in order if v in set(table["variant"])]].reset_index().itertuples():
        lines.append(f"| {r.variant} | {r.seeds} | {_pct(r.moved_share)} | {_pct(r.moved_goal)} | "
                     f"{_pct(r.moved_collision)} | {_pct(r.moved_timeout)} | {_pct(r.stayed_goal)} | "
                     f"{_pct(r.stayed_collision)} | {_pct(r.stayed_timeout)} |")
    return "\n".join(lines) + "\n"


def write_failures(root: Path, baseline: str = "ddpg") -> pd.DataFrame:
    """``screen_failures.md`` and ``screen_failures.csv`` in ``root`` (the screen's) from its finished runs."""
    root = Path(root)
    table = failure_table(root)
    head = ("## Learner screen, where each variant fails (issue 41)\n\n"
            "The lane-change stage's epochs of every finished run, split by whether the cut-in vehicle moved: the "
            "goal, collision and time-out rate of each part (each seed's rate, then the mean over seeds). Built by "
            "`python experiments/learner_screen.py table`.\n\n")
    table.to_csv(root / "screen_failures.csv", index=False, float_format="%.6f")
    (root / "screen_failures.md").write_text(head + failure_markdown(table, baseline))
    return table


def combination_table(seeds: pd.DataFrame, combination: str, parts: tuple[str, ...], baseline: str = "ddpg"
                      ) -> pd.DataFrame:
    """``combination`` against ``baseline`` (the screen's verdict) and against each of ``parts`` alone (does
    the rest of the combination add on top of it?), paired on the seeds each pair shares: ``against, adds,
    paired_seeds, goal, against_goal, gain, p_improvement, p_low, p_high, verdict``."""
    rows = []
    for against in (baseline, *parts):
        pair = seeds[seeds["variant"].isin([combination, against])]
        if combination not in set(pair["variant"]) or against not in set(pair["variant"]):
            continue
        r = screen_table(pair, against).set_index("variant").loc[combination]
        shared = sorted(set(pair[pair["variant"] == combination]["seed"]) & set(pair[pair["variant"] == against]["seed"]))
        on = pair[pair["seed"].isin(shared)].groupby("variant")["goal"].mean()
        rest = "+".join(p for p in parts if p != against) if against != baseline else combination
        rows.append({"against": against, "adds": rest, "paired_seeds": int(r["paired_seeds"]),
                     "goal": float(on[combination]), "against_goal": float(on[against]), "gain": float(r["gain"]),
                     "p_improvement": float(r["p_improvement"]), "p_low": float(r["p_low"]), "p_high": float(r["p_high"]),
                     "verdict": r["verdict"] if against == baseline else _verdict(r["p_improvement"], r["p_low"], r["gain"], ADDS)})
    return pd.DataFrame(rows)


def combination_markdown(table: pd.DataFrame, combination: str) -> str:
    lines = [f"| {combination} against | what it measures | paired seeds | {combination} | against | gain | "
             "P(improvement) [95% CI] | verdict |", "|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        what = "the combination" if r.adds == combination else f"{r.adds} on top of {r.against}"
        lines.append(f"| {r.against} | {what} | {r.paired_seeds} | {_pct(r.goal)} | {_pct(r.against_goal)} | "
                     f"{100 * r.gain:+.1f} pts | {r.p_improvement:.2f} [{r.p_low:.2f}, {r.p_high:.2f}] | {r.verdict} |")
    return "\n".join(lines) + "\n"


def write_combination(root: Path, combination: str, parts: tuple[str, ...], baseline: str = "ddpg") -> pd.DataFrame:
    """``combination_<combination>.md`` and ``.csv`` in ``root`` (the screen's) from its finished runs."""
    root = Path(root)
    seeds = per_seed(root)
    table = combination_table(seeds, combination, parts, baseline)
    head = (f"## Learner screen, the combination `{combination}` (issue 41)\n\n"
            "Rule (fixed before its runs, `experiments/learner_screen/README.md`, \"The combination\"): the stage goal "
            f"over all 400 epochs, paired; against `{baseline}` the screen's verdict, against each part alone whether "
            "the rest adds on top of it. Built by `python experiments/learner_screen.py table`.\n\n")
    table.to_csv(root / f"combination_{combination}.csv", index=False, float_format="%.6f")
    (root / f"combination_{combination}.md").write_text(head + combination_markdown(table, combination))
    return table


def _stage_curves(runs_root: Path, stage: str, block: int) -> dict[str, list[np.ndarray]]:
    """Per method, each finished run's learning goal rate in each ``block`` epochs of ``stage``."""
    per_method: dict[str, list[np.ndarray]] = {}
    for run in find_runs(runs_root, finished_only=True):
        m = pd.read_csv(run / "metrics.csv")
        st = m[m["stage"] == stage]
        if st.empty:
            continue
        per_method.setdefault(run.parent.name, []).append(st.groupby(st["stage_epoch"] // block)["goal"].mean().to_numpy())
    return per_method


def budget_table(runs_root: Path, stage: str = "test", block: int = 200) -> pd.DataFrame:
    """Issue 41's budget question, from finished runs that have ``stage``: per method, the learning goal rate in
    each ``block`` epochs of the stage (mean over seeds) and the per-seed change from the first block to the
    last. ``method, seeds, block_<k>...`` (``k``: the block's first stage epoch), ``last_minus_first``,
    ``last_minus_first_low``/``_high`` (95% bootstrap interval over seeds), ``last_minus_previous``."""
    rows = []
    for method, curves in sorted(_stage_curves(runs_root, stage, block).items()):
        a = np.array(curves)
        change = a[:, -1] - a[:, 0]
        mean, low, high = interval(change)
        rows.append({"method": method, "seeds": len(a), **{f"block_{k * block}": float(v) for k, v in enumerate(a.mean(0))},
                     "last_minus_first": mean, "last_minus_first_low": low, "last_minus_first_high": high,
                     "last_minus_previous": float(np.mean(a[:, -1] - a[:, -2])) if a.shape[1] > 1 else np.nan})
    return pd.DataFrame(rows)


def budget_beyond(runs_root: Path, reference_epoch: int, stage: str = "test", block: int = 200) -> pd.DataFrame:
    """The budget question of longer runs (README, "The budget"): per method, the per-seed change from the
    ``block`` epochs starting at ``reference_epoch`` of ``stage`` to its last ``block``, its mean and 95%
    bootstrap interval over seeds, and the verdict: ``still improves`` (the interval above 0), ``declines``
    (below 0) or ``plateaued``. Columns ``method, seeds, block_<k>..., last_minus_reference, _low, _high,
    verdict``."""
    rows = []
    for method, curves in sorted(_stage_curves(runs_root, stage, block).items()):
        a = np.array(curves)
        ref = reference_epoch // block
        if a.shape[1] <= ref:
            raise ValueError(f"{runs_root}: {method}'s {stage} stage ends before epoch {reference_epoch}")
        mean, low, high = interval(a[:, -1] - a[:, ref])
        verdict = "still improves" if low > 0 else "declines" if high < 0 else "plateaued"
        rows.append({"method": method, "seeds": len(a), **{f"block_{k * block}": float(v) for k, v in enumerate(a.mean(0))},
                     "last_minus_reference": mean, "last_minus_reference_low": low,
                     "last_minus_reference_high": high, "verdict": verdict})
    return pd.DataFrame(rows)


def budget_markdown(table: pd.DataFrame, block: int = 200) -> str:
    blocks = [c for c in table.columns if c.startswith("block_")]
    head = " | ".join(f"epochs {c.removeprefix('block_')}-{int(c.removeprefix('block_')) + block - 1}" for c in blocks)
    lines = [f"| method | seeds | {head} | last block minus first [95% CI] | last minus the one before |",
             "|---|---|" + "---|" * len(blocks) + "---|---|"]
    for r in table.to_dict("records"):
        cells = " | ".join(_pct(r[c]) for c in blocks)
        lines.append(f"| {r['method']} | {r['seeds']} | {cells} | {100 * r['last_minus_first']:+.1f} pts "
                     f"[{100 * r['last_minus_first_low']:+.1f}, {100 * r['last_minus_first_high']:+.1f}] | "
                     f"{100 * r['last_minus_previous']:+.1f} pts |")
    return "\n".join(lines) + "\n"


def write_budget(runs_root: Path, out: Path) -> pd.DataFrame:
    """``budget.md`` and ``budget.csv`` in ``out`` from the finished runs under ``runs_root`` (:func:`budget_table`)."""
    table = budget_table(runs_root)
    table.to_csv(Path(out) / "budget.csv", index=False, float_format="%.6f")
    head = ("## Budget: the test stage's learning goal rate per 200 epochs (issue 41)\n\n"
            "From the committed full runs (`experiments/results/runs`), mean over seeds; a learner that still improved at "
            "the stage's end would gain from more epochs. Built by `python experiments/learner_screen.py table`.\n\n")
    (Path(out) / "budget.md").write_text(head + budget_markdown(table))
    return table


def write_budget_beyond(runs_root: Path, out: Path, reference_epoch: int = 800, name: str = "budget3000") -> pd.DataFrame:
    """``<name>.md`` and ``.csv`` in ``out`` from the finished runs under ``runs_root`` (:func:`budget_beyond`)."""
    table = budget_beyond(runs_root, reference_epoch)
    table.to_csv(Path(out) / f"{name}.csv", index=False, float_format="%.6f")
    blocks = [c for c in table.columns if c.startswith("block_")]
    last = blocks[-1].removeprefix("block_")
    lines = ["## Budget: does DDPG still improve after 1000 test epochs? (issue 41)\n",
             "Rule (fixed before its runs, `experiments/learner_screen/README.md`, \"The budget\"): per seed, the "
             f"learning goal rate over the last 200 epochs (from epoch {last}) minus that over epochs "
             f"{reference_epoch}-{reference_epoch + 199}, the mean over seeds with its 95% bootstrap interval. Built by "
             f"`python experiments/learner_screen.py table` from the finished runs under `{repo_relative(runs_root)}`.\n",
             "| method | seeds | " + " | ".join(f"{int(c.removeprefix('block_'))}-{int(c.removeprefix('block_')) + 199}"
                                              for c in blocks)
             + f" | last minus epochs {reference_epoch}-{reference_epoch + 199} [95% CI] | verdict |",
             "|---|---|" + "---|" * len(blocks) + "---|---|"]
    for r in table.to_dict("records"):
        lines.append(f"| {r['method']} | {r['seeds']} | " + " | ".join(_pct(r[c]) for c in blocks)
                     + f" | {100 * r['last_minus_reference']:+.1f} pts [{100 * r['last_minus_reference_low']:+.1f}, "
                     f"{100 * r['last_minus_reference_high']:+.1f}] | {r['verdict']} |")
    (Path(out) / f"{name}.md").write_text("\n".join(lines) + "\n")
    return table
