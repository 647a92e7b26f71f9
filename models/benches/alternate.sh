#!/usr/bin/env bash
# Compares stagger binaries on one scene by alternating short one-thread runs and
# taking the median user CPU time of each: on a shared host a run's wall time
# moves with the other tenants' load, and alternating gives every binary the
# same share of it, while CPU time leaves out the time the thread was not
# running at all.
#
#   models/benches/alternate.sh SCENE T_END RUNS BINARY...
#   e.g. models/benches/alternate.sh models/scenes/ch3_eta20.toml 4 8 old/stagger target/release/stagger
#
# Each run writes to out/alternate/<n>; the last line per binary gives the
# median, the range and the speed relative to the first binary.
set -euo pipefail
scene=$1; t_end=$2; runs=$3; shift 3
mkdir -p out/alternate
for r in $(seq "$runs"); do
  n=0
  for b in "$@"; do
    n=$((n + 1))
    rm -rf "out/alternate/$n"
    /usr/bin/time -f "%U" -o out/alternate/cpu.txt \
      "$b" run "$scene" --t-end "$t_end" --threads 1 --out "out/alternate/$n" --quiet > /dev/null 2>&1
    echo "$n $b $(tail -1 out/alternate/cpu.txt)"
  done
done | python3 -c '
import sys, statistics as st
runs = {}
for line in sys.stdin:
    n, b, u = line.split()
    runs.setdefault((int(n), b), []).append(float(u))
first = None
for (n, b), v in sorted(runs.items()):
    m = st.median(v)
    first = first or m
    print(f"{b}: median user CPU {m:.2f} s over {len(v)} runs ({min(v):.2f} .. {max(v):.2f}); speed relative to the first {first / m:.3f}")
'
