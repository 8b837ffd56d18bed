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
failures=0

fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
# expect CODE command...: runs it, output in $OUT/log
expect() {
  want=$1
  shift
  "$@" >"$OUT/log" 2>&1
  got=$?
  if [ "$got" -ne "$want" ]; then
    cat "$OUT/log"
    fail "expected exit $want, got $got: $*"
  fi
}
expect_log() {
  grep -qF -- "$1" "$OUT/log" || { cat "$OUT/log"; fail "output lacks: $1"; }
}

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

expect 0 "$KESTREL" run "$EXAMPLE" --out "$OUT/real" --quiet --clock real --workers 2 --duration 0.2
grep -q '"clock": "real"' "$OUT/real/summary.json" || fail "--clock real"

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
