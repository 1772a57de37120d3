#!/bin/bash
# Interleaved A/B of the env's throughput (hmp.experiments.env_benchmarks.env_throughput: v1, all subtasks
# present, uniform random actions, resets included), the code of BEFORE against AFTER (two checkouts), one
# process per measurement (libsumo runs one simulation per process), ROUNDS rounds of A then B.
# Prints each measurement's wall-clock steps/s and CPU-time steps/s (steps / process_time: less sensitive
# to other jobs on a shared machine, though not immune), then the medians and their ratio.
# usage: experiments/refactor_check/env_ab.sh BEFORE AFTER [STEPS [ROUNDS]]   (PYTHON: this checkout's .venv)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
py=${PYTHON:-$here/../../.venv/bin/python}
before=$(cd "$1" && pwd); after=$(cd "$2" && pwd); steps=${3:-20000}; rounds=${4:-3}
out=$(mktemp)
for r in $(seq "$rounds"); do
  for side in before after; do
    code=${!side}
    (cd "$code" && PYTHONPATH=$code "$py" -c "
import time
from hmp.experiments.env_benchmarks import env_throughput
c0 = time.process_time(); res = env_throughput($steps); cpu = time.process_time() - c0
print('$side', round(res['steps_per_s']), round($steps / cpu))") | tee -a "$out"
  done
done
"$py" - "$out" <<'PY'
import sys, statistics as st
rows = [l.split() for l in open(sys.argv[1])]
med = {s: (st.median(int(r[1]) for r in rows if r[0] == s), st.median(int(r[2]) for r in rows if r[0] == s))
       for s in ("before", "after")}
for s, (w, c) in med.items():
    print(f"median {s}: {w:,.0f} steps/s wall, {c:,.0f} steps/s CPU time")
print(f"after / before: {med['after'][0] / med['before'][0]:.2f}x wall, {med['after'][1] / med['before'][1]:.2f}x CPU time")
PY
rm -f "$out"
echo "machine: $(lscpu | grep 'Model name' | sed 's/  */ /g'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
