#!/bin/sh
# The README's promise, checked: the shipped forest flight in real time on 2 workers (its
# worker layout in executive/examples/forest.yaml) has no deadline miss and a
# trajectory.csv bit-identical to the simulated-time run.
#
# A run in real time depends on the host. The determinism half is asserted every time:
# whenever a real-clock run had no miss and no skipped release, its trajectory must equal
# the sim run's byte for byte (LET: outputs become visible at deadlines, so which worker
# ran a job, and when, cannot matter). Every run with a miss must end degraded (exit 1),
# never reached. After the first try that misses, the host is measured before anything
# is excused (and before more tries, which cost CI time on a host that cannot pass):
#   - overloaded (1-minute load average above the number of cores): skipped (exit 77,
#     ctest's SKIP_RETURN_CODE) with the load and the counts;
#   - otherwise cyclictest (rt-tests, the standard wake-up latency probe) runs one
#     SCHED_FIFO thread per core at the plant worker's priority, woken every 2 ms, for
#     PROBE_SECONDS (15). If it measures a wake-up later than the plant loop's 2 ms
#     deadline, the host itself cannot hold the deadline (no Kestrel code runs in the
#     probe): skipped with both figures. If the host holds it, the flight is tried up to
#     3 times; 3 tries with misses on such a host FAIL.
# On the 2-vCPU dev VM, idle, cyclictest wakes up to 10.8 ms late, both threads together
# (the whole VM is descheduled), about twice a second (docs/executive.md, "Real clock on a
# virtual machine"); the zero-miss run was seen there in 1 of 13 tries.
# Usage: realtime_flight.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
fail() { echo "realtime flight test: FAIL: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
. "$(dirname "$0")/../host_load.sh"  # cores, load, overloaded
field() {  # FILE KEY: the first integer value of "KEY": in a summary.json
  sed -n "s/^  \"$2\": \([0-9]*\),*$/\1/p" "$1" | head -1
}

"$KESTREL" run "$SCHEDULE" --forest-seed 1 --speed 7 --no-pictures -q --out "$WORK/sim" \
  > "$WORK/sim.log" 2>&1
code=$?
[ "$code" -eq 0 ] || { cat "$WORK/sim.log"; fail "the sim flight exited $code (expected reached, 0)"; }

counts=""
deadline_us=2000
probe_s=${PROBE_SECONDS:-15}
worst_us=""
for try in 1 2 3; do
  before=$(load)
  "$KESTREL" run "$SCHEDULE" --forest-seed 1 --speed 7 --no-pictures -q --clock real \
    --workers 2 --out "$WORK/real$try" > "$WORK/real$try.log" 2>&1
  code=$?
  after=$(load)
  summary="$WORK/real$try/summary.json"
  [ -s "$summary" ] || { cat "$WORK/real$try.log"; fail "try $try: no summary.json"; }
  misses=$(field "$summary" deadline_misses)
  skipped=$(field "$summary" skipped_releases)
  # Every task on the worker the layout gives it (the table's wkr column).
  for task in dynamics collision_monitor logger; do
    grep -A6 "\"$task\": {" "$summary" | grep -q '"worker": 0' || fail "$task not on worker 0"
  done
  for task in camera perception mpc; do
    grep -A6 "\"$task\": {" "$summary" | grep -q '"worker": 1' || fail "$task not on worker 1"
  done
  echo "try $try: exit $code, $misses deadline misses, $skipped skipped releases (load $before -> $after, $cores cores)"
  if [ "$misses" = 0 ] && [ "$skipped" = 0 ]; then
    [ "$code" -eq 0 ] || { cat "$WORK/real$try.log"; fail "try $try: no miss, but exit $code"; }
    cmp "$WORK/sim/trajectory.csv" "$WORK/real$try/trajectory.csv" \
      || fail "try $try: no miss, but trajectory.csv differs from the sim run"
    rows=$(wc -l < "$WORK/real$try/trajectory.csv")
    echo "realtime flight test: OK (try $try: 0 misses, trajectory.csv identical to sim, $rows lines)"
    exit 0
  fi
  # A run with misses must say so: degraded, exit 1, never reached.
  [ "$code" -eq 1 ] || fail "try $try: $misses misses but exit $code (expected 1, degraded)"
  grep -q '"name": "degraded"' "$summary" || fail "try $try: $misses misses but not degraded"
  counts="$counts $misses"
  [ "$try" -gt 1 ] && continue   # the host was measured after try 1 and holds 2 ms
  if overloaded "$before" || overloaded "$after"; then
    echo "realtime flight test: SKIP: the host is overloaded (load $before -> $after on $cores" \
      "cores); try 1 missed deadlines (misses:$counts), reported degraded"
    exit 77
  fi
  # The host, without Kestrel: the tightest deadline is the plant loop's 2 ms (500 Hz).
  command -v cyclictest >/dev/null 2>&1 \
    || fail "try 1 missed (misses:$counts) and cyclictest (Debian rt-tests) is not installed to measure the host"
  cyclictest -q -m -t "$cores" -a "0-$((cores - 1))" -p 80 -i "$deadline_us" -d 0 -D "$probe_s" \
    > "$WORK/cyclictest.txt" 2>&1 || { cat "$WORK/cyclictest.txt"; fail "cyclictest failed"; }
  worst_us=$(sed -n 's/^T:.* Max: *\([0-9]*\).*/\1/p' "$WORK/cyclictest.txt" | sort -n | tail -1)
  [ -n "$worst_us" ] || { cat "$WORK/cyclictest.txt"; fail "no Max latency in cyclictest's output"; }
  if [ "$worst_us" -gt "$deadline_us" ]; then
    echo "realtime flight test: SKIP: on an unloaded host try 1 missed deadlines" \
      "(misses:$counts), reported degraded; the host itself wakes a SCHED_FIFO thread up to" \
      "$worst_us us late (cyclictest, $cores threads, 2 ms period, $probe_s s) against the 2 ms" \
      "deadline (docs/executive.md, \"Real clock on a virtual machine\")"
    exit 77
  fi
  echo "host: worst wake-up latency $worst_us us in $probe_s s (cyclictest): it holds 2 ms; trying again"
done
fail "3 tries missed deadlines (misses:$counts) on a host whose worst wake-up latency is" \
  "$worst_us us (cyclictest, $probe_s s), within the 2 ms deadline"
