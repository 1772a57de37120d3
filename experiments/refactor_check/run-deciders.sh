#!/bin/bash
# The refactor check's runs of the MP agent's decision layers with the code of CODE_DIR into OUT, then hash
# them: the MP agent of bitcheck.yaml (the paper's DDQN), mps-shared-critic and mps-critic-reuse (the critic
# decides), each a 0.06 shortening. Compare two trees with compare.py as for run.sh.
# usage: experiments/refactor_check/run-deciders.sh CODE_DIR OUT   (PYTHON defaults to this checkout's .venv)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
code=$(cd "$1" && pwd); out=$(mkdir -p "$2" && cd "$2" && pwd)
py=${PYTHON:-$here/../../.venv/bin/python}
cd "$code"
export PYTHONPATH=$code
hmp() { "$py" -c 'from hmp.cli import app; app()' "$@"; }
hmp reproduce --profile "$here/bitcheck.yaml" --methods mps --out "$out/main" --jobs 1 --force
hmp reproduce --profile "$here/bitcheck-shared.yaml" --out "$out/shared" --jobs 1 --force
hmp reproduce --profile "$here/bitcheck-critic-reuse.yaml" --out "$out/reuse" --jobs 1 --force
cd "$out" && find . -path '*/runs/*' \( -name metrics.csv -o -name probes.csv -o -name greedy_evals.csv \
    -o -path '*/policy/*' -o -name mp_library.json \) -type f | sort | xargs sha256sum > "$out/hashes.txt"
