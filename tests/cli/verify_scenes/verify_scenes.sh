#!/bin/sh
# Scenes written only for verification, and the placement checks, on real logs read in place
# from ../shared/data (UZH-FPV indoor_forward_3, EuRoC V1_02) against hand-written scenes:
#  - a scene without start and goal verifies; `kestrel run` refuses it, saying why;
#  - the UZH log starts 0.88 m below the scene's ground: refused first, with the frame hint,
#    not reported as contacts; moved up 1 m (--transform) it is clean, its least clearance
#    the ground's, computed here from the file with awk; moved up 0.9 m its first sample
#    touches the ground: a contact at t = 0, not a refusal;
#  - EuRoC clean in the room (clearance from awk); starting inside a desk, or wholly outside
#    the scene's bounds: refused, the obstacle / bounds named;
#  - the headerless PX4 CSV of the issue is refused with its hint;
#  - control bytes in a bad cell of every reader's input never reach the message raw.
# Usage: verify_scenes.sh KESTREL DATA_DIR HERE WORKDIR SCHEDULE. Exit 77 without the data.
set -u
KESTREL=$1
DATA=$2
HERE=$3
OUT=$4
SCHEDULE=$5
UZH=$DATA/traj_uzh_fpv/indoor_forward_3_snapdragon_with_gt.txt
EUROC=$DATA/traj_euroc/V102_groundtruth.csv
ULOG=$DATA/px4_ulog/sample_log_small.ulg
for f in "$UZH" "$EUROC" "$ULOG"; do [ -f "$f" ] || { echo "$f not found: skipped"; exit 77; }; done
rm -rf "$OUT"
mkdir -p "$OUT"
. "$(dirname "$0")/../expect.sh"
# The least z of a TUM / EuRoC file's position (column 4 / 4), minus the radius, as verify
# prints a clearance.
least_clearance() {  # FILE SEPARATOR OFFSET_M
  awk -F"$2" -v off="$3" '!/^#/ && NF > 3 { z = $4 + off; if (n++ == 0 || z < m) m = z }
    END { printf "%+.4f", m - 0.1 }' "$1"
}

# ---- verify-only scene, refused by run ----
expect 2 "$KESTREL" run "$SCHEDULE" --scene "$HERE/uzh_hall.yaml" --out "$OUT/run" -q
expect_log "uzh_hall.yaml:5: 'start' is missing: a scene to fly (kestrel run, kestrel eval) needs 'start' and 'goal'"

# ---- UZH-FPV: starts below the ground ----
expect 2 "$KESTREL" verify "$UZH" --scene "$HERE/uzh_hall.yaml"
expect_log "indoor_forward_3_snapdragon_with_gt.txt: the first sample (t = 0.0000 s (file clock 4908.7917 s), at (7.607, 0.246, -0.881) m) is 0.881 m below the ground plane z = 0 of"
expect_log "is the log in another frame than the scene: NED (--frame ned) or offset or rotated (--transform x,y,z,yaw_deg)?"
grep -q "contact" "$OUT/log" && fail "the below-ground start was reported as contacts"

expect 0 "$KESTREL" verify "$UZH" --scene "$HERE/uzh_hall.yaml" --transform 0,0,1,0
want=$(least_clearance "$UZH" " " 1)
expect_log "min clearance  $want m at t = "
expect_log "ground"

expect 1 "$KESTREL" verify "$UZH" --scene "$HERE/uzh_hall.yaml" --transform 0,0,0.9,0
expect_log "first contact  t = 0.0000 s (file clock 4908.7917 s)"

# ---- EuRoC V1_02 in a hand-written Vicon room ----
expect 0 "$KESTREL" verify "$EUROC" --scene "$HERE/vicon_room.yaml"
want=$(least_clearance "$EUROC" "," 0)
expect_log "min clearance  $want m at t = "
expect 2 "$KESTREL" verify "$EUROC" --scene "$HERE/vicon_room_desk_at_start.yaml"
expect_log "m inside obstacle 0 (box, line 6, desk) of"
expect_log "the track starts inside an obstacle"
expect 2 "$KESTREL" verify "$EUROC" --scene "$HERE/far_away.yaml"
expect_log "V102_groundtruth.csv: the track lies wholly outside the scene's bounds"

# ---- the headerless PX4 CSV of the issue (ulog2csv without its header) ----
"$KESTREL" ulog dump "$ULOG" --topic vehicle_local_position | tail -n +2 >"$OUT/vlp.csv"
expect 2 "$KESTREL" verify "$OUT/vlp.csv" --scene "$HERE/uzh_hall.yaml"
expect_log "vlp.csv: not a plausible flight (euroc"
expect_log "a headerless PX4 CSV (ulog2csv) is not EuRoC, verify the .ulg itself"

# ---- control bytes never echoed raw ----
esc=$(printf '\033[31m\001\177')
printf '0 1 2 3 0 0 0 1\n0.1 1 2 %sx 0 0 0 1\n' "$esc" >"$OUT/ctl.tum"
printf '#timestamp,x,y,z,qw,qx,qy,qz\n1000,1,2,3,1,0,0,0\n2000,1,%s,3,1,0,0,0\n' "$esc" >"$OUT/ctl.euroc.csv"
printf 't_s,px,py,pz\n0,1,2,3\n0.1,%s,2,3\n' "$esc" >"$OUT/ctl.csv"
printf 'name: x\nobstacles:\n  - {type: "%s"}\n' "$esc" >"$OUT/ctl_scene.yaml"
printf 'name: x\nbounds: {min: [0, 0, 0], max: [1, 1, "%s"]}\n' "$esc" >"$OUT/ctl_bounds.yaml"
printf '%s%s' "$esc" "$esc" >"$OUT/ctl.bin"
check_printable() {  # the message of the last command holds no control byte but newline
  if tr -d '\n' <"$OUT/log" | LC_ALL=C grep -q '[[:cntrl:]]'; then
    cat -v "$OUT/log"
    fail "raw control bytes in the message: $1"
  fi
}
for f in ctl.tum ctl.euroc.csv ctl.csv ctl.bin; do
  expect 2 "$KESTREL" verify "$OUT/$f" --scene "$HERE/uzh_hall.yaml"
  check_printable "$f"
done
expect 2 "$KESTREL" verify "$ULOG" --scene "$HERE/uzh_hall.yaml" --topic "$esc"
check_printable "ULog --topic"
for f in ctl_scene.yaml ctl_bounds.yaml; do
  expect 2 "$KESTREL" verify "$EUROC" --scene "$OUT/$f"
  check_printable "$f"
done
expect 2 "$KESTREL" verify "$EUROC" --scene "$HERE/vicon_room.yaml" --transform "1,2,$esc"
check_printable "--transform"
expect 2 "$KESTREL" verify "$EUROC" --scene "$HERE/vicon_room.yaml" --format "$esc"
check_printable "--format"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "verify scenes test: OK"
