#!/bin/sh
# `make bench`: every benchmark suite built in BUILD/bench, then the timing budget of the
# default flight, each as JSON into OUT (default bench/out): bench_<suite>.json (Google
# Benchmark, every repetition and the aggregates) and budget.json. Each file says where it
# was measured: Google Benchmark's context block (host_name, num_cpus, mhz_per_cpu,
# load_avg, caches, date) plus, from --benchmark_context, what it lacks (cpu_model,
# compiler, build_type, commit); budget.json its "context" with the same keys. Compare two
# such folders with tools/bench_compare.py (docs/results.md, "Benchmarks that travel").
# Usage: tools/bench.sh [BUILD] [OUT]     Exit: that of `kestrel budget` (1: a p99 over budget).
set -e
BUILD=${1:-build}
OUT=${2:-bench/out}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
rm -f "$OUT"/bench_*.json "$OUT"/budget.json

cache_value() { sed -n "s/^$1:[A-Z]*=//p" "$BUILD/CMakeCache.txt" | head -n 1; }
# Context values may not hold the separators of --benchmark_context (',' and '=').
clean() { printf '%s' "$1" | tr ',=' ';:'; }
cpu_model=$(sed -n 's/^model name[[:space:]]*:[[:space:]]*//p' /proc/cpuinfo | head -n 1)
cxx=$(cache_value CMAKE_CXX_COMPILER)
compiler=$("$cxx" --version 2>/dev/null | head -n 1)
build_type=$(cache_value CMAKE_BUILD_TYPE)
commit=$(git -C "$ROOT" describe --always --dirty --tags 2>/dev/null || echo unknown)
context="cpu_model=$(clean "$cpu_model"),compiler=$(clean "$compiler"),build_type=$(clean "$build_type"),commit=$(clean "$commit"),cores_online=$(nproc)"

for b in "$BUILD"/bench/bench_*; do
  [ -x "$b" ] || continue
  name=$(basename "$b")
  echo "== $b -> $OUT/$name.json"
  "$b" --benchmark_repetitions=5 --benchmark_display_aggregates_only=true \
    --benchmark_out="$OUT/$name.json" --benchmark_out_format=json "--benchmark_context=$context"
done
# The timing-budget report of the default flight (docs/flight.md): each task's real
# work on a short recorded flight against its deadline. Exit 1 when a p99 is over budget.
status=0
if [ -x "$BUILD/kestrel" ] && [ -f "$ROOT/executive/examples/forest.yaml" ]; then
  echo "== kestrel budget executive/examples/forest.yaml -> $OUT/budget.json"
  "$BUILD/kestrel" budget "$ROOT/executive/examples/forest.yaml" --out "$BUILD/budget" || status=$?
  cp "$BUILD/budget/budget.json" "$OUT/budget.json"
fi
echo "kestrel bench: results in $OUT (compare two folders: tools/bench_compare.py OLD NEW)"
exit $status
