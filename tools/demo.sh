#!/bin/sh
# make demo: fly the default forest at 7 m/s, verify the log with FCL, say how it went.
# Exit 0 only when the flight reached the goal and the verification found no contact.
# (The Makefile's demo target has already installed the packages and built BUILD.)
set -u
BUILD=${1:-build}
OUT=${KESTREL_DEMO_OUT:-runs/demo}
SEED=${KESTREL_DEMO_SEED:-1}
SPEED=${KESTREL_DEMO_SPEED:-7}
KESTREL="$BUILD/kestrel"

rm -rf "$OUT"
echo "== kestrel run: forest seed $SEED (paper density 1/25 trees/m^2, 50 m course) at $SPEED m/s"
"$KESTREL" run executive/examples/forest.yaml --forest-seed "$SEED" --speed "$SPEED" --out "$OUT"
flight=$?
if [ "$flight" -ge 2 ]; then
  echo "kestrel demo: the flight could not run (exit $flight)" >&2
  exit 2
fi

echo "== kestrel verify $OUT"
"$KESTREL" verify "$OUT"
verified=$?

echo
echo "== demo summary"
if [ "$flight" -eq 0 ]; then echo "flight:       reached the goal"; else echo "flight:       did NOT reach the goal (exit $flight)"; fi
case "$verified" in
  0) echo "verification: clean (no contact along the logged trajectory)" ;;
  1) echo "verification: CONTACT found (see above)" ;;
  *) echo "verification: could not run (exit $verified)" ;;
esac
echo "run folder:   $OUT (summary.json, trajectory.csv, commands.csv, timing.csv, scene.yaml)"
echo "pictures:     $OUT/topdown.png  $OUT/side.png"
[ "$flight" -eq 0 ] && [ "$verified" -eq 0 ]
