#!/bin/sh
# kestrel verify on a PX4 ULog (sample_px4_events.ulg: a vertical hop to 2.16 m):
#  - clean below a plate at 2.5 m, contact with a plate whose underside is at 1.5 m, at the
#    time found here independently: the first crossing of z_enu = 1.5 - 0.1 m between two
#    logged samples of `kestrel ulog dump` (values cross-checked against @foxglove/ulog),
#    linearly interpolated, as verify sweeps the sphere;
#  - exported to TUM it verifies to the same first contact; TUM -> EuRoC -> CSV -> TUM gives
#    the same file back;
#  - --t-start/--t-end, --transform and --frame move the contact as they should;
#  - a truncated copy still verifies, with a note saying where reading stopped;
#  - the headerless CSV of the same topic is refused (microseconds read as EuRoC ns), a
#    track faster than --max-speed is refused, a binary non-ULog file is refused without
#    its bytes in the message. Exit 77 (skipped) without the data.
set -u
KESTREL=$1
DATA=$2
HERE=$3
OUT=$4
LOG=$DATA/sample_px4_events.ulg
[ -f "$LOG" ] || { echo "$LOG not found: skipped"; exit 77; }
rm -rf "$OUT"
mkdir -p "$OUT"
. "$HERE/../expect.sh"

expect 0 "$KESTREL" verify "$LOG" --scene "$HERE/plate_above.yaml"
expect_log "(ulog, 313 samples"
expect_log "track from vehicle_local_position instance 0"
expect_log "min clearance  +0.2"

# The independent answer: first upward crossing of z_enu = 1.4 m.
"$KESTREL" ulog dump "$LOG" --topic vehicle_local_position --fields timestamp,z >"$OUT/z.csv"
crossing=$(awk -F, 'NR == 2 { t0 = $1 } NR > 1 { z = -$2; t = ($1 - t0) / 1e6;
  if (NR > 2 && zp < 1.4 && z >= 1.4 && !done) { printf "%.4f\n", tp + (1.4 - zp) / (z - zp) * (t - tp); done = 1 }
  tp = t; zp = z }' "$OUT/z.csv")
[ -n "$crossing" ] || fail "no crossing of 1.4 m in the dump"
expect 1 "$KESTREL" verify "$LOG" --scene "$HERE/plate_low.yaml" --json
first_ulog=$(sed -n 's/.*"first_contact": {"begin": {"t_s": [0-9.]*, "t_rel_s": \([0-9.]*\).*/\1/p' "$OUT/log")
awk -v a="$first_ulog" -v b="$crossing" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d < 1e-3) }' ||
  fail "first contact at t_rel = '$first_ulog' s, the samples cross 1.4 m at $crossing s"
echo "first contact: verify $first_ulog s, independent $crossing s"

# Exported to TUM (what evo reads), the same flight verifies to the same first contact.
expect 0 "$KESTREL" export "$LOG" --format tum -o "$OUT/hop.tum"
expect 1 "$KESTREL" verify "$OUT/hop.tum" --scene "$HERE/plate_low.yaml" --json
expect_log "\"format\": \"tum\""
got_tum=$(sed -n 's/.*"first_contact": {"begin": {"t_s": [0-9.]*, "t_rel_s": \([0-9.]*\).*/\1/p' "$OUT/log")
[ "$got_tum" = "$first_ulog" ] || fail "TUM export: first contact at '$got_tum' s, the ULog at '$first_ulog' s"
expect 0 "$KESTREL" export "$OUT/hop.tum" --format euroc -o "$OUT/hop.csv"
expect 0 "$KESTREL" export "$OUT/hop.csv" --format csv -o "$OUT/hop_kestrel.csv"
expect 0 "$KESTREL" export "$OUT/hop_kestrel.csv" --format tum -o "$OUT/hop2.tum"
cmp -s "$OUT/hop.tum" "$OUT/hop2.tum" || fail "tum -> euroc -> csv -> tum changed the file"
expect 2 "$KESTREL" export "$LOG" --format mcap
expect_log "--format mcap exports a run folder"

# Frames and windows: before the hop (t < 15 s) nothing touches the plate; 1 m lower it
# clears it; the TUM copy read as NED flies downwards; a ULog is NED already.
expect 0 "$KESTREL" verify "$LOG" --scene "$HERE/plate_low.yaml" --t-end 15
expect_log "time window [-inf, 15] s since the file's first sample"
expect 1 "$KESTREL" verify "$LOG" --scene "$HERE/plate_low.yaml" --t-start 20 --t-end 22
expect 0 "$KESTREL" verify "$LOG" --scene "$HERE/plate_low.yaml" --transform 0,0,-1,0
expect_log "then moved by (0, 0, -1) m"
expect 0 "$KESTREL" verify "$OUT/hop.tum" --scene "$HERE/plate_low.yaml" --frame ned
expect 2 "$KESTREL" verify "$LOG" --scene "$HERE/plate_low.yaml" --frame ned
expect_log "a PX4 ULog is NED"
expect 2 "$KESTREL" verify "$LOG" --scene "$HERE/plate_low.yaml" --t-start 100
expect_log "no samples between --t-start 100 s"

# Truncated: the first 60 % of the file.
size=$(wc -c <"$LOG")
head -c $((size * 6 / 10)) "$LOG" >"$OUT/cut.ulg"
expect 0 "$KESTREL" verify "$OUT/cut.ulg" --scene "$HERE/plate_above.yaml"
expect_log "log damaged at byte"
expect_log "runs past the end of the file ($((size * 6 / 10)) bytes)"

# The headerless CSV of a ULog topic read as EuRoC: refused.
"$KESTREL" ulog dump "$DATA/sample_log_small.ulg" --topic vehicle_local_position | tail -n +2 >"$OUT/headerless.csv"
expect 2 "$KESTREL" verify "$OUT/headerless.csv" --scene "$HERE/plate_above.yaml"
expect_log "headerless.csv: not a plausible flight (euroc"
expect_log "look like microseconds"

# Faster than the bound: the hop takes ~2 s for 2 m, so 0.5 m/s refuses it.
expect 2 "$KESTREL" verify "$LOG" --scene "$HERE/plate_above.yaml" --max-speed 0.5
expect_log "exceeds max_speed_mps 0.5"

# A binary file that is not a ULog: a clear message, no raw bytes.
printf '\211PNG\r\n\032\n\001\002\003binary' >"$OUT/not_a_log.bin"
expect 2 "$KESTREL" verify "$OUT/not_a_log.bin" --scene "$HERE/plate_above.yaml"
if LC_ALL=C grep -q "$(printf '[\001-\010\016-\037\177-\377]')" "$OUT/log"; then
  fail "raw binary bytes in the message"
fi
expect 2 "$KESTREL" verify "$LOG" --scene "$HERE/plate_above.yaml" --format ulog --topic nope
expect_log "no samples of topic 'nope'"

[ "$failures" -eq 0 ] && echo "verify on ULog: all checks passed"
exit "$failures"
