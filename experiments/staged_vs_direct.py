"""Staged beside direct (issue 32): each learner's runs through ``full`` against its runs through ``direct``
on paired seeds (``hmp.analysis.profile_comparison``), from the ``run_scores.csv`` of two results folders
(``hmp table FOLDER/runs`` writes it). Writes ``staged_vs_direct.md`` and ``staged_vs_direct.csv`` into
the direct folder (or ``--out``).

Several staged folders may be given, before the direct one: each learner's seed comes from the first that
has it (``hmp.analysis.profile_comparison.staged_scores``). The committed table takes DDPG's seeds 0-1 from
the greedy reruns (the direct runs' machine, with greedy checkpoints), its seeds 2-4 and TD3's from the sweep.

Usage (repository root, with the venv)::

    python experiments/staged_vs_direct.py experiments/results/greedy-reruns experiments/results experiments/results/direct
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from hmp.analysis.profile_comparison import (SCORES_FILE, profile_comparison, profile_comparison_markdown,
                                             read_scores, staged_scores)
from hmp.paths import repo_relative

OUT_NAME = "staged_vs_direct"


def provenance(staged_dirs: list[Path], direct_dir: Path, n_staged: int, n_direct: int) -> str:
    """One line: what made the files, from which score tables, when."""
    s, d = [repo_relative(x) for x in staged_dirs], repo_relative(direct_dir)
    files = " and ".join(f"`{x}/{SCORES_FILE}`" for x in s)
    return (f"Produced by `python experiments/staged_vs_direct.py {' '.join(map(str, s))} {d}` from {files} "
            f"({n_staged} staged runs; each learner's seed from the first that has it) and `{d}/{SCORES_FILE}` "
            f"({n_direct} direct runs), on {time.strftime('%Y-%m-%d')}.")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("staged_dirs", type=Path, nargs="+", metavar="staged_dir",
                    help="results folder(s) of the staged (full) runs; a learner's seed comes from the first that has it")
    ap.add_argument("direct_dir", type=Path, help="results folder of the direct runs")
    ap.add_argument("--out", type=Path, default=None, help="where to write (default: the direct folder)")
    args = ap.parse_args(argv)
    try:
        direct = read_scores(args.direct_dir)
        staged = staged_scores([read_scores(d) for d in args.staged_dirs], direct)
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = args.out or args.direct_dir
    out.mkdir(parents=True, exist_ok=True)
    comp = profile_comparison(staged, direct)
    comp.to_csv(out / f"{OUT_NAME}.csv", index=False)
    text = profile_comparison_markdown(comp, provenance(args.staged_dirs, args.direct_dir, len(staged), len(direct)))
    (out / f"{OUT_NAME}.md").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
