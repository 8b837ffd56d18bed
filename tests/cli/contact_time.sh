#!/bin/sh
# A run's contact time and its verify's contact time print identically (one formatting
# function, executive/base/time_format.hpp): a forest flight whose collision monitor counts
# the body as a 1 m sphere (so it touches a tree within seconds), then `kestrel verify` of
# its folder with the same radius. Both print "t = REL s (file clock FILE s)"; the digits
# must be the same, and the run's flight line must show its duration the same way.
# Usage: contact_time.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
fail() { echo "contact time test: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
"$KESTREL" run "$SCHEDULE" --forest-seed 1 --speed 7 --no-pictures --out "$WORK/run" \
  --set collision_monitor.vehicle_radius_m=1.0 >"$WORK/run.log" 2>&1
code=$?
cat "$WORK/run.log"
[ "$code" -eq 1 ] || fail "the run: exit $code, want 1 (collision)"
run_time=$(sed -n 's/^kestrel: flight .*(contact with [a-z]* [0-9-]* at \(t = [0-9.]* s (file clock [0-9.]* s)\).*/\1/p' "$WORK/run.log")
[ -n "$run_time" ] || fail "no contact time on the run's flight line"
grep -q "^kestrel: flight forest seed 1: collision after [0-9]*\.[0-9][0-9][0-9][0-9] s (" "$WORK/run.log" ||
  fail "the flight line's duration is not shown with four decimals"

"$KESTREL" verify "$WORK/run" --radius 1.0 >"$WORK/verify.log" 2>&1
code=$?
cat "$WORK/verify.log"
[ "$code" -eq 1 ] || fail "verify: exit $code, want 1 (contact)"
verify_time=$(sed -n 's/^  first contact  \(t = [0-9.]* s (file clock [0-9.]* s)\),.*/\1/p' "$WORK/verify.log")
[ "$run_time" = "$verify_time" ] || fail "run says '$run_time', verify says '$verify_time'"
# The run clock starts at 0 and the first state is one 2 ms plant step later.
rel=$(echo "$run_time" | sed 's/t = \([0-9.]*\) s.*/\1/')
file=$(echo "$run_time" | sed 's/.*file clock \([0-9.]*\) s)/\1/')
first=$(sed -n '2s/,.*//p' "$WORK/run/trajectory.csv")
awk -v r="$rel" -v f="$file" -v t0="$first" 'BEGIN { d = f - r - t0; exit !(d < 1e-4 && d > -1e-4) }' ||
  fail "file clock $file - relative $rel is not the first sample's time $first"
echo "contact time test: OK (both print '$run_time')"
