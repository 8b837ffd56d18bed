#!/bin/sh
# kestrel run: exit code 0 when the run completes, the outcome's code when a plugin ends
# it, 2 for a bad schedule or option (with a message saying what and where).
set -u
KESTREL=$1
ROOT=$2
OUT=$3
EXAMPLE=$ROOT/executive/examples/counter_30hz_500hz.yaml
rm -rf "$OUT"
mkdir -p "$OUT"
. "$ROOT/tests/cli/expect.sh"

expect 0 "$KESTREL" run --help
expect_log "--set"
expect_log "--scene"

expect 0 "$KESTREL" run "$EXAMPLE" --out "$OUT/ok"
expect_log "frame_sink"
expect_log "kestrel: counter_30hz_500hz: completed (exit 0)"
for f in schedule.yaml timing.csv timing.json summary.json; do
  [ -s "$OUT/ok/$f" ] || fail "run folder lacks $f"
done
grep -q '"name": "completed"' "$OUT/ok/summary.json" || fail "summary.json: outcome"

expect 1 "$KESTREL" run "$EXAMPLE" --out "$OUT/stop" --quiet --set frame_sink.stop_after_jobs=3 \
  --set frame_sink.stop_exit_code=1 --set frame_sink.stop_outcome=collision
grep -q '"name": "collision"' "$OUT/stop/summary.json" || fail "summary.json: collision outcome"
[ -s "$OUT/log" ] && { cat "$OUT/log"; fail "--quiet printed something"; }

expect 0 "$KESTREL" run "$EXAMPLE" --out "$OUT/seed" --quiet --seed 5 --speed 7 --clock sim --workers 1 --duration 0.5
grep -q '"seed": 5' "$OUT/seed/summary.json" || fail "--seed did not reach shared_params"
grep -q '"speed_mps": 7' "$OUT/seed/summary.json" || fail "--speed did not reach shared_params"
grep -q '"sim_time_s": 0.5' "$OUT/seed/summary.json" || fail "--duration"

# Real time on a shared host may miss deadlines: then the run is degraded (exit 1), else 0.
"$KESTREL" run "$EXAMPLE" --out "$OUT/real" --quiet --clock real --workers 2 --duration 0.2 >"$OUT/log" 2>&1
got=$?
grep -q '"clock": "real"' "$OUT/real/summary.json" || fail "--clock real"
if grep -q '^  "deadline_misses": 0,' "$OUT/real/summary.json" &&
  grep -q '^  "skipped_releases": 0,' "$OUT/real/summary.json"; then
  [ "$got" -eq 0 ] || fail "a real-clock run without misses exited $got"
else
  [ "$got" -eq 1 ] || fail "a real-clock run with misses exited $got (expected 1, degraded)"
  grep -q '"name": "degraded"' "$OUT/real/summary.json" || fail "misses, but not degraded"
fi

# A run past its limits is degraded (exit 1): an injected 30 ms overrun of a 500 Hz job.
expect 1 "$KESTREL" run "$EXAMPLE" --out "$OUT/degraded" --quiet --clock real --workers 2 \
  --duration 0.3 --fault overrun@fast_source,overrun_ms=30,at_s=0.1
grep -q '"name": "degraded"' "$OUT/degraded/summary.json" || fail "an overrun run is not degraded"
grep -q 'deadline misses > limits.max_deadline_misses 0' "$OUT/degraded/summary.json" \
  || fail "degraded without its reason"

# summary.json exists from the start: a run killed with SIGKILL still has a whole one.
"$KESTREL" run "$EXAMPLE" --out "$OUT/killed" --quiet --clock real --duration 30 >/dev/null 2>&1 &
pid=$!
sleep 2.5
kill -KILL "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[ -s "$OUT/killed/summary.json" ] || fail "a killed run has no summary.json"
tail -c 3 "$OUT/killed/summary.json" | grep -q '}' || fail "a killed run's summary.json is cut"
grep -q '"name": "running"' "$OUT/killed/summary.json" || fail "a killed run's summary.json: outcome"
sim=$(sed -n 's/^  "sim_time_s": \([0-9.]*\),$/\1/p' "$OUT/killed/summary.json")
awk -v t="${sim:-0}" 'BEGIN { exit !(t >= 0.5) }' || fail "a killed run's summary.json was not updated (sim_time_s ${sim:-none})"
[ ! -e "$OUT/killed/summary.json.tmp" ] || [ -s "$OUT/killed/summary.json" ] || fail "only a temporary summary"


cat >"$OUT/bad.yaml" <<'YAML'
duration_s: 1
tasks:
  - {name: a, plugin: counter_source, rate_hz: -3}
YAML
expect 2 "$KESTREL" run "$OUT/bad.yaml" --out "$OUT/bad"
expect_log "bad.yaml:3: tasks[0].rate_hz: must be > 0 (got -3)"

expect 2 "$KESTREL" run "$OUT/missing.yaml"
expect_log "missing.yaml: cannot open schedule file"

expect 2 "$KESTREL" run "$EXAMPLE" --out "$OUT/x" --set nosuch.key=1
expect_log "--set nosuch.key=1: no task 'nosuch'"

expect 2 "$KESTREL" run "$EXAMPLE" --out "$OUT/x" --set frame_sink.nosuch=1
expect_log "frame_sink.nosuch: unknown parameter"

expect 2 "$KESTREL" run "$EXAMPLE" --clock fast

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "kestrel run: all exit-code checks passed"
