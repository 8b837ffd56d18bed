#!/bin/sh
# The forward acceleration limit (mpc.accel_forward_max_mps2, docs/mpc.md "Keeping the view
# ahead") end to end, on the world where its absence was found: `kestrel scene canopy
# --seed 1003` at 10 m/s with stereo noise. With the limit (mpc.yaml's value) the flight
# reaches the goal without contact (exit 0); with it off (10 m/s^2, the reference) the
# first detour pitches the camera 42 deg down, a 5 cm branch at the vehicle's height is
# never in the image, and the vehicle touches it at 1.23 s (collision, exit 1). If the
# second flight stops colliding after some other change, this world no longer shows what
# the limit is for: find another (docs/results.md "Hard worlds").
# Usage: view_ahead_flight.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
fail() { echo "view ahead test: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
"$KESTREL" scene canopy --seed 1003 -o "$WORK/canopy.yaml" > /dev/null || fail "kestrel scene failed"
# Flies the world as NAME with extra ARGS; sets $code (exit) and $got (summary.json's outcome).
fly() {
  name=$1
  shift
  "$KESTREL" run "$SCHEDULE" --scene "$WORK/canopy.yaml" --speed 10 --seed 1003 --noise stereo \
    --no-pictures --out "$WORK/$name" -q "$@" > "$WORK/$name.log" 2>&1
  code=$?
  got=$(sed -n 's/.*"name": "\([a-z_]*\)".*/\1/p' "$WORK/$name/summary.json" | head -1)
  echo "$name: $got, exit $code"
}

fly limited
[ "$got:$code" = "reached:0" ] || { cat "$WORK/limited.log"; fail "with the limit: '$got', exit $code (expected reached, 0)"; }
fly unlimited --set mpc.accel_forward_max_mps2=10
[ "$got:$code" = "collision:1" ] || fail "with the limit off: '$got', exit $code (expected collision, 1)"
grep -q 'contact with cylinder' "$WORK/unlimited/summary.json" || fail "no contact named in summary.json"
echo "view ahead test: OK"
