#!/bin/bash
# `kestrel replay FLIGHT.bag --depth T --pose T` against the direct replay of the same
# sequence (docs/ros.md, "Bags"; docs/replay.md). kestrel_tum_to_bag writes TUM fr1_rpy as a
# bag (librosbag_storage: 32FC1 depth + CameraInfo + Odometry of the body) into a temp dir;
# both replays must give the same commands: the same rows at the same times from the same
# source, the accelerations within TOL_ACCEL m/s^2 and the yaw within TOL_YAW rad.
#   replay_bag_test.sh BUILD_DIR DATA_DIR
# Exit 77 (ctest SKIP) without the data.
set -euo pipefail
build=$(cd "$1" && pwd)
data=$2/tum_fr1_rpy_48
[ -d "$data" ] || { echo "replay_bag_test: SKIP: no data at $data"; exit 77; }
tmp=$(mktemp -d /tmp/kestrel-replay-bag-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "replay_bag_test: FAIL: $*"; exit 1; }

"$build/kestrel_tum_to_bag" --tum "$data" --out "$tmp/flight.bag" --encoding 32FC1
# end_after_s 0: the bag's odometry ends 0.05 s after the last frame (tum_to_bag) where the
# ground truth goes on, so plans after the last frame would start from different states.
common=(--set player.end_after_s=0 -q)
"$build/kestrel" replay "$tmp/flight.bag" --depth /camera/depth/image_rect_raw \
  --pose /mavros/local_position/odom --out "$tmp/bag" "${common[@]}" || fail "bag replay: exit $?"
"$build/kestrel" replay "$data" --out "$tmp/dir" "${common[@]}" || fail "direct replay: exit $?"

/usr/bin/python3 - "$tmp/bag/commands.csv" "$tmp/dir/commands.csv" <<'PY'
import csv, math, sys
# Tolerances: the two inputs differ only in rounding. The bag's stamps are ros::Time from
# double seconds (~0.2 us off the text's), its depth float32 metres of the same PNG values,
# its velocities differences of double-second stamps (relative error ~1e-5); Ipopt's 10
# iterations carry such input differences through at about their own size. 1e-3 m/s^2 is
# 1e-4 of the 10 m/s^2 bound and far below any change of plan.
TOL_ACCEL, TOL_YAW = 1e-3, 1e-4
bag = list(csv.DictReader(open(sys.argv[1])))
direct = list(csv.DictReader(open(sys.argv[2])))
fails = []
if len(bag) != len(direct) or len(bag) < 40:
    fails.append("rows: bag %d, direct %d (want equal, >= 40)" % (len(bag), len(direct)))
worst_a = worst_y = 0.0
mpc = 0
for i, (b, d) in enumerate(zip(bag, direct)):
    if b["t_s"] != d["t_s"] or b["source"] != d["source"] or b["fallback"] != d["fallback"]:
        fails.append("row %d: bag %s %s %s, direct %s %s %s" % (i, b["t_s"], b["source"], b["fallback"],
                                                               d["t_s"], d["source"], d["fallback"]))
        continue
    mpc += b["source"] == "mpc"
    da = max(abs(float(b[k]) - float(d[k])) for k in ("ax", "ay", "az"))
    dy = abs(math.remainder(float(b["yaw_rad"]) - float(d["yaw_rad"]), 2 * math.pi))
    worst_a, worst_y = max(worst_a, da), max(worst_y, dy)
    if da > TOL_ACCEL or dy > TOL_YAW:
        fails.append("row %d (t %s): |da| %.3g m/s^2, |dyaw| %.3g rad" % (i, b["t_s"], da, dy))
if mpc == 0:
    fails.append("no MPC plan in either replay")
print("replay_bag_test: %d commands (%d mpc) agree: max |da| %.3g m/s^2, max |dyaw| %.3g rad"
      % (len(bag), mpc, worst_a, worst_y))
for f in fails[:10]:
    print("replay_bag_test: FAIL: " + f)
sys.exit(1 if fails else 0)
PY
# Bad input: a topic the bag does not have is named with the bag's topics.
set +e
"$build/kestrel" replay "$tmp/flight.bag" --depth /nope --pose /mavros/local_position/odom \
  --out "$tmp/bad" -q 2>"$tmp/err"
code=$?
set -e
[ $code = 2 ] || fail "missing depth topic: exit $code (want 2)"
grep -q "no messages on the depth topic '/nope' (the bag has: " "$tmp/err" || { cat "$tmp/err"; fail "message"; }
# A file that is not a bag.
echo junk >"$tmp/junk.bag"
set +e
"$build/kestrel" replay "$tmp/junk.bag" --depth /camera/depth/image_rect_raw \
  --pose /mavros/local_position/odom --out "$tmp/bad" -q 2>"$tmp/err"
code=$?
set -e
[ $code = 2 ] || fail "not a bag: exit $code (want 2)"
grep -q "junk.bag: not a readable ROS bag" "$tmp/err" || { cat "$tmp/err"; fail "message"; }
echo "replay_bag_test: OK"
