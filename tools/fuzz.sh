#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each until
# FUZZ_RUNS executions or FUZZ_SECONDS seconds, whichever comes first (docs/fuzzing.md).
#   tools/fuzz.sh [READER...]        (default: every reader in tests/fuzz/CMakeLists.txt)
# Env: FUZZ_RUNS (10000000), FUZZ_SECONDS (3600), FUZZ_BUILD (build-fuzz), FUZZ_JOBS (1).
# The corpus folders are read in place (the real data is never copied); new inputs go to
# build-fuzz/corpus/READER, crashes to build-fuzz/crashes/READER (copy a crash into
# tests/fuzz/regressions/READER/ once fixed, so `make test` replays it for ever).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${FUZZ_BUILD:-$root/build-fuzz}
runs=${FUZZ_RUNS:-10000000}
seconds=${FUZZ_SECONDS:-3600}
jobs=${FUZZ_JOBS:-1}
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DKESTREL_FUZZ=ON -DKESTREL_SANITIZE=address,undefined >/dev/null
cmake --build "$build" -j "$(nproc)" --target kestrel_fuzz_targets
readers=${*:-scene schedule params trajectory urdf sdf mesh}
status=0
for r in $readers; do
  mkdir -p "$build/corpus/$r" "$build/crashes/$r"
  corpus=()
  while IFS= read -r p; do
    [ -z "$p" ] && continue
    if [ -d "$p" ]; then corpus+=("$p"); elif [ -f "$p" ]; then
      # libFuzzer takes folders: a single seed file gets a folder of one symlink.
      mkdir -p "$build/seedfiles/$r" && ln -sf "$p" "$build/seedfiles/$r/$(basename "$p")"
    fi
  done <"$build/fuzz/$r.corpus"
  [ -d "$build/seedfiles/$r" ] && corpus+=("$build/seedfiles/$r")
  echo "kestrel: fuzzing $r for up to $runs runs or $seconds s"
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=0 \
    "$build/tests/fuzz/fuzz_$r" -runs="$runs" -max_total_time="$seconds" -max_len=65536 \
    -timeout=10 -rss_limit_mb=2048 -jobs="$jobs" -workers="$jobs" -print_final_stats=1 \
    -artifact_prefix="$build/crashes/$r/" "$build/corpus/$r" "${corpus[@]}" \
    2>&1 | tee "$build/fuzz_$r.log" | grep -E "^#[0-9]+ +(DONE|pulse)|stat::|ERROR|SUMMARY|Test unit" || true
  if ls "$build/crashes/$r"/* >/dev/null 2>&1; then
    echo "kestrel: $r: crash inputs in $build/crashes/$r"
    status=1
  fi
done
exit $status
