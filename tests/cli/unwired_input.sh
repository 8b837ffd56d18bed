#!/bin/sh
# kestrel run refuses a flight schedule that leaves a required input unwired: the forest
# schedule without `dynamics.estimate -> mpc.state` exits 2 naming mpc.state and the file
# instead of flying as "hold" until the timeout. The same schedule with only the optional
# logger inputs unwired still flies (exit 0 or 1: the short run times out).
set -u
KESTREL=$1
SCHEDULE=$2
OUT=$3
rm -rf "$OUT"
mkdir -p "$OUT"
grep -v 'to: mpc.state' "$SCHEDULE" >"$OUT/no_state.yaml"
grep -q 'to: mpc.state' "$OUT/no_state.yaml" && { echo "FAIL: the channel is still there"; exit 1; }
"$KESTREL" run "$OUT/no_state.yaml" --forest-seed 1 --duration 0.1 --out "$OUT/no_state" >"$OUT/log" 2>&1
code=$?
cat "$OUT/log"
[ "$code" -eq 2 ] || { echo "FAIL: expected exit 2, got $code"; exit 1; }
grep -qF "no_state.yaml:" "$OUT/log" || { echo "FAIL: the message does not name the file"; exit 1; }
grep -qF "mpc.state: input not connected" "$OUT/log" || { echo "FAIL: the message does not name mpc.state"; exit 1; }

grep -v 'to: logger\.' "$SCHEDULE" >"$OUT/no_logger_inputs.yaml"
"$KESTREL" run "$OUT/no_logger_inputs.yaml" --forest-seed 1 --duration 0.1 -q --out "$OUT/no_logger" >"$OUT/log" 2>&1
code=$?
[ "$code" -le 1 ] && [ -s "$OUT/no_logger/summary.json" ] ||
  { cat "$OUT/log"; echo "FAIL: optional inputs unwired: expected a flight, got exit $code"; exit 1; }
echo "unwired input: OK"
