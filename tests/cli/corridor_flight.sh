#!/bin/sh
# The corridor with its moving goal end to end: `kestrel run` of the shipped schedule on a
# `kestrel scene corridor` course adds the goal task (summary.json reports it), the flight
# reaches the end of the arc (within 5 m of the scene's goal, no contact: exit 0) and
# stays between the corridor's walls the whole way. A flight cut short by --duration is a
# timeout with exit 1 (the flight extension's after_run exit code, no std::exit).
# Usage: corridor_flight.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
fail() { echo "corridor test: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
"$KESTREL" scene corridor --seed 1 --length 35 -o "$WORK/corridor.yaml" > /dev/null || fail "kestrel scene failed"
grep -q '^goal_arc: {center_m: \[0, 30\], turn: left}' "$WORK/corridor.yaml" || fail "the scene has no goal_arc"

"$KESTREL" run "$SCHEDULE" --scene "$WORK/corridor.yaml" --speed 5 --no-pictures --out "$WORK/run" -q > "$WORK/run.log" 2>&1
code=$?
cat "$WORK/run.log"
grep -q '"goal.published": [1-9]' "$WORK/run/summary.json" || fail "no goal task ran (summary.json lacks goal.published)"
outcome=$(sed -n 's/.*"outcome": "\([a-z]*\)".*/\1/p' "$WORK/run/summary.json" | tail -1)
[ "$outcome:$code" = "reached:0" ] || fail "outcome '$outcome' with exit $code (expected reached, 0)"
# Between the walls: centre-line radius 30 m about (0, 30), 8 m wide (walls at 26 and 34 m).
awk -F, 'NR > 1 { r = sqrt($2 * $2 + ($3 - 30) * ($3 - 30)); if (r < 26.1 || r > 33.9) bad++; n++ }
         END { if (n < 100 || bad > 0) { print n " samples, " bad " outside the corridor"; exit 1 } }' \
  "$WORK/run/trajectory.csv" || fail "the flight left the corridor"

"$KESTREL" run "$SCHEDULE" --scene "$WORK/corridor.yaml" --speed 5 --duration 1 --no-pictures --out "$WORK/short" -q \
  > "$WORK/short.log" 2>&1
code=$?
grep -q '"outcome": "timeout"' "$WORK/short/summary.json" || fail "a 1 s flight is not a timeout"
[ "$code" -eq 1 ] || fail "a timed-out flight must exit 1 (got $code)"
echo "corridor test: OK"
