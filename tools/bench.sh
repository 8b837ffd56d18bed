#!/bin/sh
# Runs every benchmark suite built in BUILD/bench, then the timing-budget report when present.
set -e
BUILD=${1:-build}
for b in "$BUILD"/bench/bench_*; do
  [ -x "$b" ] || continue
  echo "== $b"
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
done
# The timing-budget report of the default flight (docs/flight.md): each task's real
# work on a short recorded flight against its deadline. Exit 1 when a p99 is over budget.
if [ -x "$BUILD/kestrel" ] && [ -f executive/examples/forest.yaml ]; then
  echo "== kestrel budget executive/examples/forest.yaml"
  "$BUILD/kestrel" budget executive/examples/forest.yaml --out "$BUILD/budget"
fi
