"""hmp.analysis: Table II, Figures 4-6, statistics — all regenerated from saved run directories."""

from .table import PAPER_TABLE2, NoRunsError, find_runs, load_metrics, table2, to_markdown

__all__ = ["PAPER_TABLE2", "NoRunsError", "find_runs", "load_metrics", "table2", "to_markdown"]
