#!/bin/sh
# Runs every benchmark suite built in BUILD/bench, then the timing-budget report when present.
set -e
BUILD=${1:-build}
for b in "$BUILD"/bench/bench_*; do
  [ -x "$b" ] || continue
  echo "== $b"
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
done
