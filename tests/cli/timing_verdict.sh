#!/bin/sh
# The timing table tells the truth: a task over its budget under the sim clock misses no
# deadline, yet the table, timing.csv and summary.json say OVER BUDGET, as `kestrel budget`
# does for the same schedule.
set -u
KESTREL=$1
DIR=$2
OUT=$3
rm -rf "$OUT"
mkdir -p "$OUT"
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
"$KESTREL" run "$DIR/over_budget.yaml" --out "$OUT/over" >"$OUT/log" 2>&1 || fail "over: exit $?"
grep -Eq '^slow .* 0 +[1-9][0-9]* +0 +0  OVER BUDGET$' "$OUT/log" || { cat "$OUT/log"; fail "table row"; }
grep -Eq "0 deadline misses, [1-9][0-9]* jobs over budget \(OVER BUDGET: slow\)" "$OUT/log" ||
  { cat "$OUT/log"; fail "outcome line"; }
# Its times in the shared format (executive/base/time_format.hpp: 4 decimals).
grep -Eq "; 0\.2000 s sim time in [0-9]+\.[0-9]{4} s wall, 1 worker;" "$OUT/log" ||
  { cat "$OUT/log"; fail "outcome line: times not in the shared format"; }
grep -q ',false$' "$OUT/over/timing.csv" || fail "timing.csv within_budget"
head -1 "$OUT/over/timing.csv" | grep -q ',over_budget,.*,within_budget$' || fail "timing.csv header"
grep -q '"all_within_budget": false' "$OUT/over/summary.json" || fail "summary.json verdict"
grep -Eq '^  "over_budget": [1-9]' "$OUT/over/summary.json" || fail "summary.json over_budget"
"$KESTREL" budget "$DIR/over_budget.yaml" --out "$OUT/budget" >"$OUT/log" 2>&1
[ "$?" -eq 1 ] || fail "kestrel budget disagrees"
grep -q "OVER BUDGET" "$OUT/log" || fail "kestrel budget verdict"

"$KESTREL" run "$DIR/within_budget.yaml" --out "$OUT/within" >"$OUT/log" 2>&1 || fail "within: exit $?"
grep -q "0 jobs over budget (every task within budget)" "$OUT/log" || { cat "$OUT/log"; fail "within line"; }
grep -Eq '^quick .*  ok$' "$OUT/log" || fail "within row"
grep -q '"all_within_budget": true' "$OUT/within/summary.json" || fail "summary.json within"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "timing verdict test: OK"
