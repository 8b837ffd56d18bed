#!/bin/sh
# The flight end to end on a short forest course: `kestrel run` of the shipped schedule
# writes the whole run folder, its exit code agrees with summary.json's outcome, and
# `kestrel verify` of the folder agrees with the collision monitor. Then bad input exits
# 2, and a run killed mid-flight leaves a readable trajectory.csv.
# Usage: flight_run.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
fail() { echo "flight test: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
"$KESTREL" scene forest --seed 3 --length 15 -o "$WORK/course.yaml" > /dev/null || fail "kestrel scene failed"

"$KESTREL" run "$SCHEDULE" --scene "$WORK/course.yaml" --speed 4 --out "$WORK/run" -q > "$WORK/run.log" 2>&1
code=$?
cat "$WORK/run.log"
[ "$code" -le 1 ] || fail "kestrel run exit $code"
for f in trajectory.csv commands.csv horizons.csv timing.csv summary.json schedule.yaml scene.yaml topdown.png side.png; do
  [ -s "$WORK/run/$f" ] || fail "run folder lacks $f"
done
head -1 "$WORK/run/trajectory.csv" | grep -qx 't_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az' || fail "trajectory.csv header"
grep -q '"flight": {' "$WORK/run/summary.json" || fail "summary.json has no flight section"
outcome=$(sed -n 's/.*"outcome": "\([a-z]*\)".*/\1/p' "$WORK/run/summary.json" | tail -1)
case "$outcome:$code" in
  reached:0 | collision:1 | timeout:1) ;;
  *) fail "outcome '$outcome' with exit $code" ;;
esac
"$KESTREL" verify "$WORK/run" > "$WORK/verify.log" 2>&1
verified=$?
cat "$WORK/verify.log"
if [ "$outcome" = collision ]; then [ "$verified" -eq 1 ] || fail "monitor saw a contact, verify exit $verified"; fi
if [ "$outcome" = reached ]; then [ "$verified" -eq 0 ] || fail "reached, but verify exit $verified"; fi

# Bad input: exit 2 with a message.
"$KESTREL" run "$SCHEDULE" --scene "$WORK/missing.yaml" --out "$WORK/bad" -q > "$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "a missing scene must exit 2"
"$KESTREL" run "$SCHEDULE" --scene "$WORK/course.yaml" --forest-seed 1 --out "$WORK/bad" -q > "$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "--scene with --forest-seed must exit 2"
grep -q "not both" "$WORK/bad.log" || fail "message for --scene with --forest-seed"

# Killed mid-run: what was flushed is whole lines (a cut last line at most).
"$KESTREL" run "$SCHEDULE" --forest-seed 2 --speed 3 --out "$WORK/killed" -q > /dev/null 2>&1 &
pid=$!
sleep 3
kill -KILL "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
rows=$(wc -l < "$WORK/killed/trajectory.csv")
[ "$rows" -gt 1 ] || fail "a killed run left no trajectory rows"
bad=$(head -n -1 "$WORK/killed/trajectory.csv" | awk -F, 'NR > 1 && NF != 14' | wc -l)
[ "$bad" -eq 0 ] || fail "a killed run left $bad broken rows before the last line"
echo "flight test: OK ($outcome, $rows trajectory rows flushed before the kill)"
