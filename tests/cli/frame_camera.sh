#!/bin/sh
# The camera settings have one source: `--set camera.fx_px=400` reaches perception through
# the depth frames (summary.json: perception.camera_fx_px is 400, and 320 without it).
set -u
KESTREL=$1
SCHEDULE=$2
OUT=$3
rm -rf "$OUT"
mkdir -p "$OUT"
for fx in default 400; do
  set_fx=""
  [ "$fx" = default ] || set_fx="--set camera.fx_px=$fx"
  # shellcheck disable=SC2086
  "$KESTREL" run "$SCHEDULE" --forest-seed 1 --duration 0.5 -q --out "$OUT/$fx" $set_fx >"$OUT/log" 2>&1
  code=$?
  [ "$code" -le 1 ] || { cat "$OUT/log"; echo "FAIL: fx $fx: exit $code"; exit 1; }
done
grep -q '"perception.camera_fx_px": 320' "$OUT/default/summary.json" ||
  { echo "FAIL: default flight: perception did not use fx 320"; exit 1; }
grep -q '"perception.camera_fx_px": 400' "$OUT/400/summary.json" ||
  { grep camera_fx "$OUT/400/summary.json"; echo "FAIL: --set camera.fx_px=400 did not reach perception"; exit 1; }
echo "frame camera: OK"
