#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each until
# FUZZ_RUNS executions or FUZZ_SECONDS seconds, whichever comes first (docs/fuzzing.md).
#   tools/fuzz.sh [READER...]        (default: every reader in tests/fuzz/CMakeLists.txt)
# Env: FUZZ_RUNS (10000000), FUZZ_SECONDS (3600), FUZZ_BUILD (build-fuzz), FUZZ_JOBS (1),
# FUZZ_NICE (0; e.g. 19 on a shared machine: the fuzzers only, not the build),
# FUZZ_SKIP_BUILD (unset; 1: run the binaries already in FUZZ_BUILD, e.g. while it builds),
# FUZZ_TIMEOUT (10 s of wall time for one input; raise it under nice on a loaded machine,
# where a starved process can wait that long for the CPU),
# FUZZ_CPU_SECONDS (unset; N: instead of one run of FUZZ_SECONDS wall time, sessions on the
# same corpus until their CPU time adds up to N s or their executions to FUZZ_RUNS: under
# FUZZ_NICE=19 on a shared machine the fuzzer then soaks up the idle CPU for its hour).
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
cpu_budget=${FUZZ_CPU_SECONDS:-}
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
# Sets $cpu_s to the CPU seconds (user + system) of this shell's finished children. It must
# not run in a subshell (`$(...)`), whose `times` would count the subshell's children only.
children_cpu_s() {
  times >"$build/.times.$$"
  cpu_s=$(awk 'NR == 2 { n = 0; for (i = 1; i <= 2; i++) { split($i, t, /[ms]/); n += t[1] * 60 + t[2] }
                         printf "%d", n }' "$build/.times.$$")
}
trap 'rm -f "$build/.times.$$"' EXIT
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
  # One libFuzzer session of up to $1 s wall time and $2 executions; its output is
  # appended to build-fuzz/fuzz_READER.log, and its execution count left in $session_units.
  fuzz_session() {
    local log="$build/fuzz_$r.session.log"
    # The CPU time is printed too: on a shared machine an hour of wall time is less of CPU.
    TIMEFORMAT="kestrel: $r: %R s wall, %U s user, %S s system"
    time UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=$asan_options \
      nice -n "$niceness" "$build/tests/fuzz/fuzz_$r" -runs="$2" -max_total_time="$1" -max_len=65536 \
      -timeout="$timeout" -report_slow_units="$timeout" -rss_limit_mb=2048 "${parallel[@]}" -print_final_stats=1 \
      -artifact_prefix="$build/crashes/$r/" "$build/corpus/$r" "${corpus[@]}" \
      2>&1 | tee "$log" | grep -E "^#[0-9]+ +(DONE|pulse)|stat::|ERROR|SUMMARY|Test unit" || true
    cat "$log" >>"$build/fuzz_$r.log"
    session_units=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    session_units=${session_units:-0}
  }
  crashed() { ls "$build/crashes/$r"/* 2>/dev/null | grep -qv '/slow-unit-'; }
  : >"$build/fuzz_$r.log"
  if [ -z "$cpu_budget" ]; then
    echo "kestrel: fuzzing $r for up to $runs runs or $seconds s"
    fuzz_session "$seconds" "$runs"
  else
    echo "kestrel: fuzzing $r for up to $runs runs or $cpu_budget s of CPU time"
    units=0 sessions=0
    children_cpu_s && cpu0=$cpu_s
    while ! crashed; do
      children_cpu_s && left=$(( cpu_budget - (cpu_s - cpu0) ))
      # With one job a session's wall time is at least its CPU time, so it never overshoots
      # the budget. (With FUZZ_JOBS > 1 the CPU time runs ahead of the wall time, and the
      # executions are in the jobs' own fuzz-N.log files, not counted here.)
      [ "$left" -lt 30 ] || [ "$units" -ge "$runs" ] && break
      [ "$left" -gt "$seconds" ] && left=$seconds
      fuzz_session "$left" $(( runs - units ))
      units=$(( units + session_units )) sessions=$(( sessions + 1 ))
    done
    children_cpu_s
    echo "kestrel: $r: $sessions sessions, $units executions, $(( cpu_s - cpu0 )) s CPU"
  fi
  # A slow unit (slower than the timeout, as libFuzzer keeps it) is a note, not a crash.
  if crashed; then
    echo "kestrel: $r: crash inputs in $build/crashes/$r"
    status=1
  fi
done
exit $status
