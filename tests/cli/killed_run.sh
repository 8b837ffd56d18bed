#!/bin/sh
# A run killed with SIGKILL mid-flight: `kestrel verify` and `kestrel export` of its folder
# use the records up to the cut and say where it is (docs/file-formats.md, "Run folder").
#  1. A real kill: a forest flight (sim clock) killed once its trajectory.csv passes 150 kB.
#     verify, export tum and export mcap must succeed; a last line without its newline must
#     be named in a note; the MCAP reads back (@mcap/core) against the folder.
#  2. The same folder with every file cut mid-line / mid-record by this script (a kill lands
#     anywhere; step 1 may find whole lines): each note names its file and line (or record
#     and byte), and the outputs hold exactly the whole rows before the cut.
# Usage: killed_run.sh KESTREL SCHEDULE READBACK_MJS WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
READBACK=$3
OUT=$4
. "$(dirname "$0")/expect.sh"
rm -rf "$OUT"
mkdir -p "$OUT"
RUN=$OUT/killed

"$KESTREL" run "$SCHEDULE" --forest-seed 1 --speed 3 -q --no-pictures --out "$RUN" \
  >"$OUT/run.log" 2>&1 &
pid=$!
i=0
while [ "$i" -lt 400 ]; do  # at most 20 s
  size=$(stat -c %s "$RUN/trajectory.csv" 2>/dev/null || echo 0)
  [ "$size" -gt 150000 ] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.05
  i=$((i + 1))
done
kill -KILL "$pid" 2>/dev/null || fail "the flight ended before it was killed"
wait "$pid" 2>/dev/null
grep -q '"name": "running"' "$RUN/summary.json" || fail "summary.json: not a killed run's"

# A file's whole lines (without the header) and whether its last line is cut.
whole_rows() { tr -cd '\n' <"$1" | wc -c | awk '{ print $1 - 1 }'; }
is_cut() { [ -s "$1" ] && [ "$(tail -c 1 "$1" | od -An -c | tr -d ' ')" != '\n' ]; }

check_folder() {  # FOLDER: verify, export tum, export mcap; notes for each cut file
  dir=$1
  expect 0 "$KESTREL" verify "$dir"
  expect_log "CLEAN"
  expect_log "(kestrel, $(whole_rows "$dir/trajectory.csv") samples"
  if is_cut "$dir/trajectory.csv"; then
    expect_log "note: last line $(($(whole_rows "$dir/trajectory.csv") + 2)) is cut (no newline: a killed run); skipped (the $(whole_rows "$dir/trajectory.csv") rows before it are used)"
  fi
  expect 0 "$KESTREL" export "$dir" --format tum -o "$dir.tum"
  [ "$(grep -vc '^#' "$dir.tum")" -eq "$(whole_rows "$dir/trajectory.csv")" ] ||
    fail "$dir.tum: not the whole rows of trajectory.csv"
  expect 0 "$KESTREL" export "$dir" --format mcap -o "$dir.mcap"
  for f in trajectory.csv commands.csv horizons.csv; do
    if is_cut "$dir/$f"; then
      expect_log "$dir/$f: last line $(($(whole_rows "$dir/$f") + 2)) is cut (no newline: a killed run); skipped"
    fi
  done
  cp "$OUT/log" "$dir.export.log"
  node "$READBACK" "$dir.mcap" "$dir" >"$OUT/log" 2>&1
  code=$?
  [ "$code" -eq 77 ] || [ "$code" -eq 0 ] || { cat "$OUT/log"; fail "$dir.mcap: read back"; }
}
check_folder "$RUN"

# 2. Cut by hand: each CSV in the middle of a line (half way through the file, inside its
# last column too: such a cut line still parses, but is cut all the same), points.bin
# inside a record.
CUT=$OUT/cut
cp -r "$RUN" "$CUT"
for f in trajectory.csv commands.csv horizons.csv; do
  size=$(stat -c %s "$CUT/$f")
  truncate -s $((size / 2)) "$CUT/$f"
  # Half a file may land just after a newline: then cut one more byte.
  is_cut "$CUT/$f" || truncate -s $((size / 2 - 1)) "$CUT/$f"
done

points=$(stat -c %s "$CUT/points.bin")
truncate -s $((points / 2)) "$CUT/points.bin"
check_folder "$CUT"
for f in trajectory.csv commands.csv horizons.csv; do
  is_cut "$CUT/$f" || fail "$f was not cut"
done
grep -q "note: $CUT/points.bin: record [0-9]* at byte [0-9]* is cut" "$CUT.export.log" ||
  fail "no note for the cut points.bin"

# 3. trajectory.csv cut one byte before a row's end (inside az): the cut row parses, and is
# skipped all the same (verify, export).
AZ=$OUT/cut_az
cp -r "$RUN" "$AZ"
rows=$(whole_rows "$RUN/trajectory.csv")
head -n $((rows / 2)) "$RUN/trajectory.csv" | head -c -2 >"$AZ/trajectory.csv"
check_folder "$AZ"
is_cut "$AZ/trajectory.csv" || fail "trajectory.csv was not cut inside az"
[ "$(whole_rows "$AZ/trajectory.csv")" -eq $((rows / 2 - 2)) ] || fail "cut_az: rows"

[ "$failures" -eq 0 ] || exit 1
echo "killed run test: OK"
