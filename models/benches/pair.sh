#!/usr/bin/env bash
# Compares two stagger binaries by running them at the same time, one on each of
# two cores (taskset), then again with the cores swapped: whatever the host does
# meanwhile (other tenants, frequency, memory traffic) hits both runs alike, which
# alternating runs cannot promise. Each pair gives a ratio B/A of summary.json's
# cell_updates_per_second; the median of the ratios is the comparison.
#
#   models/benches/pair.sh A B ROUNDS SCENE T_END [run options...]
#   e.g. models/benches/pair.sh old/stagger target/release/stagger 3 models/scenes/ch3_eta20.toml 30
#
# Both binaries share the memory bandwidth while they run, so absolute rates are
# below those of a run alone; the ratio is what this measures. An A/A run (the
# same binary twice) gave ratios 0.92 and 1.03 per pair: single pairs are noisy,
# the median over swapped pairs is not.
set -euo pipefail
A=$1; B=$2; rounds=$3; scene=$4; t_end=$5; shift 5
mkdir -p out/pair
rate() { python3 -c "import json; print(json.load(open('$1/summary.json'))['cell_updates_per_second'])"; }
for r in $(seq "$rounds"); do
  for swap in 0 1; do
    if [ "$swap" = 0 ]; then ca=0; cb=1; else ca=1; cb=0; fi
    rm -rf out/pair/a out/pair/b
    taskset -c $ca "$A" run "$scene" --t-end "$t_end" --threads 1 --quiet --out out/pair/a "$@" > /dev/null 2> out/pair/a.log &
    pa=$!
    taskset -c $cb "$B" run "$scene" --t-end "$t_end" --threads 1 --quiet --out out/pair/b "$@" > /dev/null 2> out/pair/b.log &
    pb=$!
    if ! wait $pa || ! wait $pb; then
      echo "a run failed: see out/pair/a.log and out/pair/b.log" >&2
      exit 1
    fi
    echo "$(rate out/pair/a) $(rate out/pair/b)"
  done
done | python3 -c '
import sys, statistics as st
a, b = [], []
for line in sys.stdin:
    x, y = map(float, line.split())
    a.append(x); b.append(y)
    print(f"A {x:.4e}  B {y:.4e}  B/A {y / x:.3f}", flush=True)
print(f"median A {st.median(a):.4e}  B {st.median(b):.4e}  median of the ratios B/A {st.median([y / x for x, y in zip(a, b)]):.3f}")
'
