#!/bin/bash
# `kestrel verify FLIGHT.bag --topic T`: a bag written with librosbag_storage from TUM fr1_rpy
# (kestrel_tum_to_bag, into a temp dir) verified against two scenes, and the bad inputs.
#   verify_bag_test.sh BUILD_DIR DATA_DIR
# Exit 77 (ctest SKIP) without the data.
set -euo pipefail
build=$(cd "$1" && pwd)
data=$2/tum_fr1_rpy_48
[ -d "$data" ] || { echo "verify_bag_test: SKIP: no data at $data"; exit 77; }
tmp=$(mktemp -d /tmp/kestrel-verify-bag-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "verify_bag_test: FAIL: $*"; exit 1; }

"$build/kestrel_tum_to_bag" --tum "$data" --out "$tmp/flight.bag"
odom=/mavros/local_position/odom
# The camera hovers near (1.3, 0.6, 1.6) in fr1_rpy (groundtruth.txt), starting at (1.291,
# 0.638, 1.532): a sphere whose surface passes 2 cm from the start is hit (one around the
# start would be refused as a frame mismatch, docs/verify.md),
# one 5 m away is not.
cat >"$tmp/hit.yaml" <<'EOF'
start: [0, 0, 1.5]
goal: [5, 0, 1.5]
ground_plane: false
obstacles:
  - {type: sphere, center: [1.3, 0.6, 2.05], radius: 0.5}
EOF
cat >"$tmp/clear.yaml" <<'EOF'
start: [0, 0, 1.5]
goal: [5, 0, 1.5]
ground_plane: false
obstacles:
  - {type: sphere, center: [6.3, 0.6, 1.6], radius: 0.5}
EOF

status=0
"$build/kestrel" verify "$tmp/flight.bag" --topic $odom --scene "$tmp/clear.yaml" --json \
  >"$tmp/clear.json" || status=$?
[ $status = 0 ] || fail "clear scene: exit $status (want 0)"
# The same samples as the bag's odometry messages (181), the path length as computed from the
# ground truth over the same stamps, independently, in Python.
/usr/bin/python3 - "$tmp/clear.json" "$data/groundtruth.txt" "$data/rgbd_assoc_subset.txt" <<'EOF' || exit 1
import json, math, sys
r = json.load(open(sys.argv[1]))
def find(d, key):
    if isinstance(d, dict):
        for k, v in d.items():
            if k == key: return v
            x = find(v, key)
            if x is not None: return x
    return None
samples = find(r, "samples")
depth = [float(l.split()[2]) for l in open(sys.argv[3]) if l.strip() and not l.startswith("#")]
t0, t1 = depth[0] - 0.2, depth[-1] + 0.05
gt = [list(map(float, l.split()[:4])) for l in open(sys.argv[2]) if l.strip() and not l.startswith("#")]
gt = [g for g in gt if t0 <= g[0] <= t1]
length = sum(math.dist(a[1:4], b[1:4]) for a, b in zip(gt, gt[1:]))
got_length = find(r, "path_length_m")
ok = samples == len(gt) and got_length is not None and abs(got_length - length) < 1e-6
print("verify_bag_test: samples %s (ground truth %d), path length %s m (ground truth %.6f m)"
      % (samples, len(gt), got_length, length))
sys.exit(0 if ok else 1)
EOF

status=0
"$build/kestrel" verify "$tmp/flight.bag" --topic $odom --scene "$tmp/hit.yaml" >"$tmp/hit.txt" ||
  status=$?
[ $status = 1 ] || { cat "$tmp/hit.txt"; fail "sphere on the path: exit $status (want 1, contact)"; }

expect_error() {  # WANT_TEXT, then the verify arguments: exit 2 and the message
  local want=$1
  shift
  local st=0
  "$build/kestrel" verify "$@" >"$tmp/err.txt" 2>&1 || st=$?
  [ $st = 2 ] || { cat "$tmp/err.txt"; fail "$*: exit $st (want 2)"; }
  grep -qF -- "$want" "$tmp/err.txt" || { cat "$tmp/err.txt"; fail "$*: no '$want' in the message"; }
}
expect_error "no messages on topic '/nope' (the bag has: /camera/depth/camera_info (sensor_msgs/CameraInfo)" \
  "$tmp/flight.bag" --topic /nope --scene "$tmp/clear.yaml"
expect_error "is sensor_msgs/Image, not geometry_msgs/PoseStamped" \
  "$tmp/flight.bag" --topic /camera/depth/image_rect_raw --scene "$tmp/clear.yaml"
expect_error "is a ROS bag: give the pose topic with --topic T" \
  "$tmp/flight.bag" --scene "$tmp/clear.yaml"
head -c 100 "$tmp/flight.bag" >"$tmp/broken.bag"
expect_error "not a readable ROS bag" "$tmp/broken.bag" --topic $odom --scene "$tmp/clear.yaml"
echo "verify_bag_test: ok"
