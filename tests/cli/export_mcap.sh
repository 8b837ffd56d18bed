#!/bin/sh
# `kestrel export RUN_DIR --format mcap` of a short forest flight, read back by an
# independent reader (tests/node/mcap_readback.mjs, @mcap/core from npm): records, schema
# names, message counts per topic against the run folder's files, monotonic log times,
# chunk / data / summary CRCs, seeking through the index. Small chunks (several per file)
# are not an option of the command: the flight is long enough for the default 1 MiB
# chunks to be several. Then the refusals: a trajectory file, no -o, --depth-images noted.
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
  --out "$WORK/run" >"$WORK/run.log" 2>&1
[ -s "$WORK/run/trajectory.csv" ] || { cat "$WORK/run.log"; fail "the run wrote no trajectory"; }

"$KESTREL" export "$WORK/run" --format mcap -o "$WORK/run.mcap" --depth-images >"$WORK/export.log" 2>&1
code=$?
cat "$WORK/export.log"
[ "$code" -eq 0 ] || fail "export: exit $code"
grep -q "note: depth images asked for, but the run folder holds none" "$WORK/export.log" ||
  fail "no note that the run holds no depth images"
grep -q "note: the run folder holds no per-frame obstacle or edge points" "$WORK/export.log" ||
  fail "no note that the run holds no per-frame points"
node "$READBACK" "$WORK/run.mcap" "$WORK/run"
code=$?
[ "$code" -eq 77 ] && exit 77
[ "$code" -eq 0 ] || fail "read back: exit $code"

"$KESTREL" export "$WORK/run/trajectory.csv" --format mcap -o "$WORK/x.mcap" >"$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "a trajectory file exported as mcap must exit 2"
grep -q "exports a run folder" "$WORK/bad.log" || fail "message for a trajectory file"
"$KESTREL" export "$WORK/run" --format mcap >"$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "mcap to stdout must exit 2"
grep -q "give it with -o FILE.mcap" "$WORK/bad.log" || fail "message for a missing -o"
echo "export mcap test: OK"
