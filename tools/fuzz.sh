#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each until
# FUZZ_RUNS executions or FUZZ_SECONDS seconds, whichever comes first (docs/fuzzing.md).
#   tools/fuzz.sh [READER...]        (default: every reader in tests/fuzz/CMakeLists.txt)
# Env: FUZZ_RUNS (10000000), FUZZ_SECONDS (3600), FUZZ_BUILD (build-fuzz), FUZZ_JOBS (1),
# FUZZ_NICE (0; e.g. 19 on a shared machine: the fuzzers only, not the build),
# FUZZ_SKIP_BUILD (unset; 1: run the binaries already in FUZZ_BUILD, e.g. while it builds),
# FUZZ_TIMEOUT (10 s of wall time for one input; raise it under nice on a loaded machine,
# where a starved process can wait that long for the CPU).
# The corpus folders are read in place (the real data is never copied); new inputs go to
# build-fuzz/corpus/READER, crashes to build-fuzz/crashes/READER (copy a crash into
# tests/fuzz/regressions/READER/ once fixed, so `make test` replays it for ever).
# ASan keeps no allocation stacks and a 16 MB quarantine (1.5x the executions a second;
# docs/fuzzing.md): to see where a crash input's memory came from, run it again with
# FUZZ_ASAN_OPTIONS=detect_leaks=1.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${FUZZ_BUILD:-$root/build-fuzz}
runs=${FUZZ_RUNS:-10000000}
seconds=${FUZZ_SECONDS:-3600}
jobs=${FUZZ_JOBS:-1}
niceness=${FUZZ_NICE:-0}
timeout=${FUZZ_TIMEOUT:-10}
asan_options=${FUZZ_ASAN_OPTIONS:-detect_leaks=1:quarantine_size_mb=16:max_malloc_fill_size=0:malloc_context_size=0}
# -jobs runs the fuzzing in child processes that log to fuzz-N.log in the current folder;
# one job runs in this process, its statistics in build-fuzz/fuzz_READER.log.
parallel=()
[ "$jobs" -gt 1 ] && parallel=(-jobs="$jobs" -workers="$jobs")
readers=${*:-scene schedule params trajectory urdf sdf mesh ulog}
if [ -z "${FUZZ_SKIP_BUILD:-}" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DKESTREL_FUZZ=ON -DKESTREL_SANITIZE=address,undefined >/dev/null
  targets=()
  for r in $readers; do targets+=("fuzz_$r"); done
  cmake --build "$build" -j "$(nproc)" --target "${targets[@]}"
fi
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
  # The CPU time is printed too: on a shared machine an hour of wall time is less of CPU.
  TIMEFORMAT="kestrel: $r: %R s wall, %U s user, %S s system"
  time UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=$asan_options \
    nice -n "$niceness" "$build/tests/fuzz/fuzz_$r" -runs="$runs" -max_total_time="$seconds" -max_len=65536 \
    -timeout="$timeout" -report_slow_units="$timeout" -rss_limit_mb=2048 "${parallel[@]}" -print_final_stats=1 \
    -artifact_prefix="$build/crashes/$r/" "$build/corpus/$r" "${corpus[@]}" \
    2>&1 | tee "$build/fuzz_$r.log" | grep -E "^#[0-9]+ +(DONE|pulse)|stat::|ERROR|SUMMARY|Test unit" || true
  # A slow unit (slower than the timeout, as libFuzzer keeps it) is a note, not a crash.
  if ls "$build/crashes/$r"/* 2>/dev/null | grep -qv '/slow-unit-'; then
    echo "kestrel: $r: crash inputs in $build/crashes/$r"
    status=1
  fi
done
exit $status
