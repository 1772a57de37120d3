"""The figures say what they show (issue 44): fig_profiles' legend sits outside the panels (it covered the
MPs' and TD3's steps) and a panel names the methods it lacks; fig_retention has axis titles; figures.md
has a caption line per figure that says what its band is (fig5_test's was not explained)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
import pytest

from hmp.analysis import comparison_figures, figures
from hmp.paths import REPO_ROOT

RESULTS = REPO_ROOT / "experiments" / "results"


@pytest.fixture
def kept(monkeypatch):
    """The figures a module draws, kept open instead of closed after saving."""
    made, close = [], plt.close
    monkeypatch.setattr(plt, "close", made.append)  # figures and comparison_figures share this module
    yield made
    for fig in made:
        close(fig)


def test_the_profiles_legend_is_outside_the_panels_and_a_missing_method_is_named(kept, tmp_path):
    scores = pd.read_csv(RESULTS / "run_scores.csv")
    comparison_figures.figure_profiles(scores, tmp_path / "p.png")
    (fig,) = kept
    assert all(ax.get_legend() is None for ax in fig.axes) and len(fig.legends) == 1
    legend_box = fig.legends[0].get_window_extent(fig.canvas.get_renderer())
    for ax in fig.axes:
        assert not legend_box.overlaps(ax.get_window_extent(fig.canvas.get_renderer()))
    late = next(ax for ax in fig.axes if ax.get_title() == "late-test greedy goal")
    if scores["late_greedy_goal"].isna().any():
        notes = [t.get_text() for t in late.texts]
        assert notes and "no greedy checkpoint" in notes[0] and "DDPG" in notes[0], notes


def test_the_retention_figure_has_axis_titles(kept, tmp_path):
    ret = pd.read_csv(RESULTS / "retention.csv")
    figures.figure_retention(ret, tmp_path / "r.png")
    (fig,) = kept
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert panels and all(ax.get_xlabel() for ax in panels) and panels[0].get_ylabel() == "after learning stage"


def test_figures_md_says_what_each_band_is(tmp_path):
    for name in ("fig4_offline.png", "fig5_test.png", "fig_profiles.png", "fig_seeds.png"):
        (tmp_path / name).write_bytes(b"")
    text = figures.figure_captions(tmp_path).read_text()
    lines = {ln.split("`")[1]: ln for ln in text.splitlines() if ln.startswith("- `")}
    assert set(lines) == {"fig4_offline.png", "fig5_test.png", "fig_profiles.png", "fig_seeds.png"}
    assert "band the range over seeds (min to max" in lines["fig5_test.png"]
    assert "95% bootstrap interval" in lines["fig_profiles.png"] and "no band" in lines["fig_seeds.png"]
