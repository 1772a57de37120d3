#!/bin/bash
# Run the refactor check's short runs with the code of CODE_DIR (a git worktree) into OUT, then hash them.
# usage: experiments/refactor_check/run.sh CODE_DIR OUT   (PYTHON defaults to this checkout's .venv)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
code=$(cd "$1" && pwd); out=$(mkdir -p "$2" && cd "$2" && pwd)
py=${PYTHON:-$here/../../.venv/bin/python}
cd "$code"
export PYTHONPATH=$code
hmp() { "$py" -c 'from hmp.cli import app; app()' "$@"; }
hmp reproduce --profile "$here/bitcheck.yaml" --methods ddpg,td3,mps,qlearning --out "$out/main" --jobs 1 --force
hmp reproduce --profile "$here/bitcheck-shared.yaml" --out "$out/shared" --jobs 1 --force
hmp reproduce --profile "$here/bitcheck-reuse.yaml" --out "$out/reuse" --jobs 1 --force
cd "$out" && find . -path '*/runs/*' \( -name metrics.csv -o -name probes.csv -o -name greedy_evals.csv \
    -o -path '*/policy/*' -o -name mp_library.json \) -type f | sort | xargs sha256sum > "$out/hashes.txt"
