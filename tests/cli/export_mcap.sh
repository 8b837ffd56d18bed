#!/bin/sh
# `kestrel export RUN_DIR --format mcap` of a short forest flight, read back by an
# independent reader (tests/node/mcap_readback.mjs, @mcap/core from npm): records, schema
# names, message counts per topic against the run folder's files, monotonic log times,
# chunk / data / summary CRCs, seeking through the index, the per-frame points and depth
# images (recorded with logger.depth_every_n) byte for byte against points.bin and
# depth.bin. Small chunks (several per file) are not an option of the command: the flight is
# long enough for the default 1 MiB chunks to be several. Then: without --depth-images no
# /depth (noted), and the refusals (a trajectory file, no -o).
# Usage: export_mcap.sh KESTREL SCHEDULE READBACK_MJS WORKDIR. Exit 77 without @mcap/core.
set -u
KESTREL=$1
SCHEDULE=$2
READBACK=$3
WORK=$4
fail() { echo "export mcap test: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
"$KESTREL" run "$SCHEDULE" --forest-seed 1 --speed 7 --duration 4 --no-pictures -q \
  --set logger.depth_every_n=10 --out "$WORK/run" >"$WORK/run.log" 2>&1
[ -s "$WORK/run/trajectory.csv" ] || { cat "$WORK/run.log"; fail "the run wrote no trajectory"; }
[ -s "$WORK/run/points.bin" ] || fail "the run wrote no points.bin"
[ -s "$WORK/run/depth.bin" ] || fail "the run wrote no depth.bin (logger.depth_every_n=10)"

"$KESTREL" export "$WORK/run" --format mcap -o "$WORK/run.mcap" --depth-images >"$WORK/export.log" 2>&1
code=$?
cat "$WORK/export.log"
[ "$code" -eq 0 ] || fail "export: exit $code"
grep -q "/points/obstacles [1-9][0-9]*, /points/edges [1-9][0-9]*, /depth [1-9]" "$WORK/export.log" ||
  fail "no points or depth topics in the export"
node "$READBACK" "$WORK/run.mcap" "$WORK/run" >"$WORK/readback.log" 2>&1
code=$?
cat "$WORK/readback.log"
[ "$code" -eq 77 ] && exit 77
[ "$code" -eq 0 ] || fail "read back: exit $code"
grep -q "[1-9][0-9]* depth pixels equal" "$WORK/readback.log" || fail "no depth image checked"

"$KESTREL" export "$WORK/run" --format mcap -o "$WORK/nodepth.mcap" >"$WORK/nodepth.log" 2>&1 ||
  fail "export without --depth-images: exit $?"
grep -q "depth.bin: the run recorded depth images; --depth-images exports them" "$WORK/nodepth.log" ||
  fail "no note that depth images were left out"
grep -q ", /depth [0-9]" "$WORK/nodepth.log" && fail "/depth exported without --depth-images"
node "$READBACK" "$WORK/nodepth.mcap" "$WORK/run" || fail "read back without depth"

# The headless picture of docs/logs.md from this export: a 1200 x 1020 RGB PNG.
node "$(dirname "$READBACK")/../../tools/mcap_picture.mjs" "$WORK/run.mcap" "$WORK/run.png" 2 ||
  fail "tools/mcap_picture.mjs: exit $?"
[ "$(head -c 8 "$WORK/run.png" | od -An -tx1 | tr -d ' ')" = 89504e470d0a1a0a ] ||
  fail "run.png is not a PNG"
[ "$(od -An -tu1 -j16 -N8 "$WORK/run.png" | tr -s ' ')" = " 0 0 4 176 0 0 3 252" ] ||
  fail "run.png is not 1200 x 1020"

"$KESTREL" export "$WORK/run/trajectory.csv" --format mcap -o "$WORK/x.mcap" >"$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "a trajectory file exported as mcap must exit 2"
grep -q "exports a run folder" "$WORK/bad.log" || fail "message for a trajectory file"
"$KESTREL" export "$WORK/run" --format mcap >"$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "mcap to stdout must exit 2"
grep -q "give it with -o FILE.mcap" "$WORK/bad.log" || fail "message for a missing -o"
echo "export mcap test: OK"
