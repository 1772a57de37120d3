"""Figures 4, 5 and 6 from saved files only (DESIGN §6)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hmp.replay.episode import EpisodeRecord  # noqa: E402

from .table import METHOD_LABELS, seeds_label  # noqa: E402

COLORS = {"mps": "tab:red", "ddpg": "tab:blue", "qlearning": "tab:green", "td3": "tab:purple", "sac": "tab:brown"}
OFFLINE_TITLES = {"stage0_empty": "(a) constant speed, empty road", "stage1_lane_change": "(b) other vehicles change lanes",
                  "stage2_left_turn": "(c) left turn, oncoming vehicles", "stage3_u_turn": "(d) other vehicles turn around"}


def ema(x: np.ndarray, weight: float = 0.95) -> np.ndarray:
    out = np.empty(len(x))
    acc = x[0] if len(x) else 0.0
    for i, v in enumerate(x):
        acc = weight * acc + (1 - weight) * v
        out[i] = acc
    return out


def _curves(ax, metrics: pd.DataFrame, stage: str) -> None:
    for method, g in metrics[metrics["stage"] == stage].groupby("method"):
        runs = [ema(r.sort_values("stage_epoch")["return"].to_numpy()) for _, r in g.groupby("seed")]
        n = min(len(r) for r in runs)
        arr = np.stack([r[:n] for r in runs])
        mean = arr.mean(0)
        x = np.arange(n)
        ax.plot(x, mean, color=COLORS.get(method), label=METHOD_LABELS.get(method, method))
        if len(runs) > 1:
            ax.fill_between(x, arr.min(0), arr.max(0), color=COLORS.get(method), alpha=0.2)
    ax.set_xlabel("epoch")
    ax.set_ylabel("return (EMA 0.95)")
    ax.grid(alpha=0.3)


def figure4(metrics: pd.DataFrame, path: Path) -> Path:
    stages = [s for s in OFFLINE_TITLES if s in set(metrics["stage"])]
    fig, axes = plt.subplots(1, len(stages), figsize=(4 * len(stages), 3.2), squeeze=False)
    for ax, s in zip(axes[0], stages):
        _curves(ax, metrics, s)
        ax.set_title(OFFLINE_TITLES[s], fontsize=9)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Fig. 4: offline learning (mean over seeds, band = min-max)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# what each figure's band is: a caption line in figures.md beside the PNGs (figure_captions)
CAPTIONS = {
    "fig4_offline.png": "Fig. 4: return per offline stage (EMA 0.95), the line the mean over seeds, the shaded band "
                        "the range over seeds (min to max of the seeds' EMA curves at each epoch).",
    "fig5_test.png": "Fig. 5: return in the test stage (EMA 0.95; learning continues), the line the mean over seeds, "
                     "the shaded band the range over seeds (min to max of the seeds' EMA curves at each epoch); no band "
                     "for a method with one seed.",
    "fig6_kinematics.png": "Fig. 6: speed, heading and trajectory of the host in each method's first recorded "
                           "evaluation episode (one episode per run, no band).",
    "fig_retention.png": "Retention: goal rate (%) of each greedy probe (columns) after each learning stage (rows), "
                         "mean over seeds; no band.",
    "fig_route_mps.png": "Which MP drove each part of the route in the recorded evaluation episodes.",
    "fig_profiles.png": "Performance profiles: the share of runs whose goal rate exceeds tau, the shaded band its 95% "
                        "bootstrap interval over runs; a panel lists the methods whose runs lack that statistic.",
    "fig_seeds.png": "Goal per seed: each dot a seed (its number beside it), the bar the mean, the diamond the IQM; "
                     "no band.",
}


def figure_captions(out: Path) -> Path:
    """``figures.md``: one caption line per figure present in ``out``, saying what its line and band are."""
    lines = ["# Figures", ""]
    lines += [f"- `{name}`: {text}" for name, text in CAPTIONS.items() if (out / name).is_file()]
    path = out / "figures.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def figure5(metrics: pd.DataFrame, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    _curves(ax, metrics, "test")
    ax.set_title("Fig. 5: test stage, all subtasks at p = 0.5 (learning continues)\n"
                 "mean over seeds, band = min-max over seeds", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def figure6(episode_files: list[Path], path: Path) -> Path:
    """Speed, heading and spatio-temporal trajectory of the host, one recorded evaluation episode per method."""
    fig = plt.figure(figsize=(13, 3.8))
    ax_v, ax_h = fig.add_subplot(1, 3, 1), fig.add_subplot(1, 3, 2)
    ax_t = fig.add_subplot(1, 3, 3, projection="3d")
    seen = set()
    for f in sorted(episode_files):
        rec = EpisodeRecord.load(f)
        method = rec.method
        if method in seen:
            continue
        seen.add(method)
        x, y, yaw, v = rec.pose("host", ("x_m", "y_m", "yaw_rad", "v_mps")).T
        t = np.arange(rec.n_frames) * rec.step_length_s
        c, lab = COLORS.get(method), f"{METHOD_LABELS.get(method, method)} ({rec.outcome()})"
        ax_v.plot(t, v, color=c, label=lab)
        ax_h.plot(t, np.degrees(np.unwrap(yaw)), color=c, label=lab)
        ax_t.plot(x, y, t, color=c, label=lab)
    ax_v.set(xlabel="t (s)", ylabel="speed (m/s)", title="(a) speed")
    ax_h.set(xlabel="t (s)", ylabel="heading (deg)", title="(b) heading")
    ax_t.set(xlabel="x (m)", ylabel="y (m)", zlabel="t (s)", title="(c) spatio-temporal trajectory")
    for ax in (ax_v, ax_h):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 6: host kinematics in a recorded evaluation episode", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def figure_retention(ret: pd.DataFrame, path: Path) -> Path:
    """Heatmap per method of the retention matrix: goal rate of each probe (columns) after each learning
    stage (rows), mean over seeds."""
    methods = [m for m in ("mps", "ddpg", "qlearning") if m in set(ret["method"])] + \
              sorted(set(ret["method"]) - {"mps", "ddpg", "qlearning"})
    probes = list(dict.fromkeys(ret["probe"]))
    stages = list(dict.fromkeys(ret["after_stage"]))  # one row order for every panel: labels on the first only
    fig, axes = plt.subplots(1, len(methods), figsize=(3.2 * len(methods) + 2.2, 3.4), squeeze=False,
                             sharey=True, layout="constrained")
    for k, (ax, method) in enumerate(zip(axes[0], methods)):
        r = ret[ret["method"] == method]
        grid = np.full((len(stages), len(probes)), np.nan)
        for row in r.itertuples():
            grid[stages.index(row.after_stage), probes.index(row.probe)] = row.goal
        im = ax.imshow(100 * grid, vmin=0, vmax=100, cmap="RdYlGn", aspect="auto")
        for i in range(len(stages)):
            for j in range(len(probes)):
                if not np.isnan(grid[i, j]):
                    ax.text(j, i, f"{100 * grid[i, j]:.0f}", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(probes)), probes, rotation=30, fontsize=7)
        ax.set_xlabel("probe (greedy, one task alone)", fontsize=8)
        if k == 0:  # sharey: the other panels show the same rows, unlabelled
            ax.set_yticks(range(len(stages)), stages, fontsize=7)
            ax.set_ylabel("after learning stage", fontsize=8)
        ax.set_title(f"{METHOD_LABELS.get(method, method)} ({seeds_label(int(r['seeds'].max()))})", fontsize=9)
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="goal %")
    fig.suptitle("Retention: probe goal rate after each learning stage (greedy, no learning)", fontsize=10)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path
