"""The files of the decisive comparisons (issue 28) that `hmp table` and `hmp reproduce` write beside
Table II, and the variant columns: a sweep of a variant (e.g. ``mps-shared-critic``: the MP agent with
settings chosen on test-stage pilots) joins Table II and the comparisons as a labelled extra column.

Files: ``comparisons.md`` (aggregates, P(improvement) over DDPG, verdicts and power), ``comparisons.csv``
(the comparisons), ``aggregates.csv`` (mean and IQM with intervals), ``run_scores.csv`` (the four scores
of every run), ``fig_profiles.png`` (performance profiles) and ``fig_seeds.png`` (goal per seed).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .comparison_figures import figure_profiles, figure_seeds
from .comparisons import aggregates, comparisons, comparisons_markdown, run_scores
from .table import METHOD_LABELS, find_runs, load_metrics

__all__ = ["VARIANT_NOTE", "parse_variants", "variant_label", "load_variants", "all_scores", "write_comparisons",
           "write_figures"]

VARIANT_NOTE = "a variant chosen on test-stage pilots"


def parse_variants(specs: list[str] | None) -> dict[str, Path]:
    """``["NAME=DIR", ...]`` -> ``{NAME: DIR}``; ``ValueError`` for a spec without ``=``, an empty or
    repeated name, or a name that is a method's."""
    out: dict[str, Path] = {}
    for spec in specs or []:
        name, sep, directory = spec.partition("=")
        name = name.strip()
        if not sep or not name or not directory:
            raise ValueError(f"--variant {spec!r}: give NAME=DIR (e.g. mps-shared-critic=experiments/results/"
                             "mps-shared-critic/runs)")
        if name in out or name in METHOD_LABELS:
            raise ValueError(f"--variant {spec!r}: the name {name!r} is " + ("given twice" if name in out else "a method's"))
        out[name] = Path(directory)
    return out


def variant_label(name: str, method: str) -> str:
    return f"{METHOD_LABELS.get(method, method)}, {name} ({VARIANT_NOTE})"


def load_variants(variants: dict[str, Path]) -> tuple[list[Path], pd.DataFrame, dict[str, list[Path]], dict[str, str]]:
    """Every variant's finished runs, renamed to the variant: ``(all runs, metrics with method = the
    variant's name, runs per variant, labels)``. A variant's runs must all be of one method."""
    frames, per, labels, every = [], {}, {}, []
    for name, d in variants.items():
        rs = find_runs(d, finished_only=True)
        m = load_metrics(rs)
        methods = sorted(set(m["method"]))
        if len(methods) != 1:
            raise ValueError(f"variant {name} ({d}): runs of several methods {methods}; give one method's sweep")
        labels[name] = variant_label(name, methods[0])
        frames.append(m.assign(method=name))
        per[name] = rs
        every += rs
    return every, (pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()), per, labels


def write_comparisons(runs: list[Path], metrics: pd.DataFrame, out: Path, provenance: str = "",
                      variant_runs: dict[str, list[Path]] | None = None, labels: dict | None = None) -> str:
    """Write the files of the module docstring under ``out`` from the runs (``metrics``: theirs) and each
    variant's runs; return ``comparisons.md``'s text ("" without a learner's run)."""
    scores = all_scores(runs, metrics, variant_runs)
    if scores.empty:
        return ""
    agg, comp = aggregates(scores), comparisons(scores)
    scores.to_csv(out / "run_scores.csv", index=False)
    agg.to_csv(out / "aggregates.csv", index=False)
    comp.to_csv(out / "comparisons.csv", index=False)
    text = comparisons_markdown(agg, comp, provenance, labels)
    (out / "comparisons.md").write_text(text)
    write_figures(scores, out, labels)
    return text


def all_scores(runs: list[Path], metrics: pd.DataFrame, variant_runs: dict[str, list[Path]] | None = None) -> pd.DataFrame:
    """:func:`hmp.analysis.comparisons.run_scores` of the runs and of each variant's, in one table."""
    frames = [run_scores(runs, metrics)]
    for name, rs in (variant_runs or {}).items():
        frames.append(run_scores(rs, load_metrics(rs), method=name))
    return pd.concat(frames, ignore_index=True)


def write_figures(scores: pd.DataFrame, out: Path, labels: dict | None = None) -> list[Path]:
    """``fig_profiles.png`` and ``fig_seeds.png`` under ``out`` (none without a learner's run)."""
    if scores.empty:
        return []
    return [figure_profiles(scores, out / "fig_profiles.png", labels), figure_seeds(scores, out / "fig_seeds.png", labels)]
