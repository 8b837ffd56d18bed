#!/bin/bash
# Kestrel's `ros` task against real ROS 1 on loopback (docs/ros.md, "Tests").
#
#   loopback_test.sh BUILD_DIR SOURCE_DIR DATA_DIR SCENARIO
#
# Starts its own master (rosmaster --core on a free port of 127.0.0.1; ROS_HOME and
# ROS_LOG_DIR in a temp dir) and always stops it, writes a bag from the data with
# kestrel_tum_to_bag into the temp dir, runs `kestrel run executive/examples/vehicle_ros.yaml`,
# plays the bag with the real `rosbag play`, and checks what Kestrel publishes with a rospy
# subscriber (check_topics.py). SCENARIO:
#   tum       TUM fr1_rpy, 16UC1 mm: tracking setpoints while it plays, a brake after it stops
#   7scenes   7-Scenes, 32FC1 m (NaN pixels), its own intrinsics: the frames reach perception
#   mismatch  TUM bag, Kestrel configured for the 7-Scenes camera: every depth frame refused
#             (counted), only brakes
# Exit 77 (ctest SKIP) when the data or the ROS tools are missing.
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
data=$3
scenario=$4
here=$src/tests/plugins/ros
py=/usr/bin/python3  # Debian's, with rospy (not a pyenv shim)

for tool in rosmaster rosbag; do
  command -v $tool >/dev/null || { echo "loopback_test: SKIP: $tool not installed (make deps)"; exit 77; }
done
case $scenario in
  tum|mismatch) seq_dir=$data/tum_fr1_rpy_48; seq_arg=--tum; enc=16UC1 ;;
  7scenes) seq_dir=$data/7scenes_tsdf_fusion_40; seq_arg=--7scenes; enc=32FC1 ;;
  *) echo "loopback_test: unknown scenario '$scenario'"; exit 2 ;;
esac
[ -d "$seq_dir" ] || { echo "loopback_test: SKIP: no data at $seq_dir"; exit 77; }

tmp=$(mktemp -d /tmp/kestrel-ros-XXXXXX)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT

port=$($py -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1
export ROS_HOME=$tmp/ros ROS_LOG_DIR=$tmp/log
mkdir -p "$ROS_HOME" "$ROS_LOG_DIR"

rosmaster --core -p "$port" >"$tmp/master.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  $py -c 'import rosgraph,sys; sys.exit(0 if rosgraph.is_master_online() else 1)' 2>/dev/null && break
  sleep 0.1
done
$py -c 'import rosgraph,sys; sys.exit(0 if rosgraph.is_master_online() else 1)' ||
  { echo "loopback_test: rosmaster did not come up on $ROS_MASTER_URI"; cat "$tmp/master.log"; exit 1; }

"$build/kestrel_tum_to_bag" $seq_arg "$seq_dir" --out "$tmp/flight.bag" --encoding $enc

sets=()
if [ "$scenario" != tum ]; then  # the 7-Scenes Kinect: fx = fy = 585, cx = 320, cy = 240
  for k in fx_px=585 fy_px=585 cx_px=320 cy_px=240; do sets+=(--set "ros.expected_$k"); done
fi
# tum also records the run (kestrel run --record): its inputs and outputs, checked below.
record=0
[ "$scenario" = tum ] && record=1
[ $record = 1 ] && sets+=(--record "$tmp/record.bag")
# Tracking is required from the TUM bag (100 Hz odometry over 1.8 s); from the shorter 30 Hz
# 7-Scenes bag a loaded machine may brake throughout (stale inputs, correctly), so there the
# check is that perception took the 32FC1 frames (obstacle points in the markers).
case $scenario in
  tum) check_args=(--expect-tracking) ;;
  7scenes) check_args=(--expect-points) ;;
  mismatch) check_args=(--expect-no-tracking) ;;
esac

$py "$here/check_topics.py" --until-file "$tmp/stop" --result "$tmp/check.json" "${check_args[@]}" \
  >"$tmp/check.log" 2>&1 &
checker=$!
pids+=($checker)
# The run ends itself 2 s after the bag's last odometry (ros.stop_after_silence_s), at the
# latest after 40 s.
# This test checks the ROS wiring and its safety, not the host's timing: on a shared 2-core
# machine a job may start late, which would end the run "degraded" (exit 1). Its copy of the
# schedule tolerates misses; what the run did is asserted below.
cp "$src/executive/examples/vehicle_ros.yaml" "$tmp/vehicle_ros.yaml"
echo "limits: {max_deadline_misses: 1000000, max_skipped_releases: 1000000, min_job_fraction: 0.5}" \
  >> "$tmp/vehicle_ros.yaml"
"$build/kestrel" run "$tmp/vehicle_ros.yaml" --duration 40 --out "$tmp/run" \
  --set ros.stop_after_silence_s=2 "${sets[@]}" >"$tmp/kestrel.log" 2>&1 &
kestrel=$!
pids+=($kestrel)

# Both nodes registered with the master (the setpoint topic has our publisher and the checker).
# A run that already ended (a bad option, no master) fails here at once, not after the loop.
for _ in $(seq 100); do
  kill -0 $kestrel 2>/dev/null ||
    { echo "loopback_test: kestrel run ended before its node registered:"; cat "$tmp/kestrel.log"; exit 1; }
  [ -e "$tmp/check.json.ready" ] &&
    rostopic info /mavros/setpoint_raw/local 2>/dev/null | grep -q kestrel_checker &&
    rostopic info /mavros/setpoint_raw/local 2>/dev/null | grep -q '/kestrel ' && break
  sleep 0.1
done
sleep 1  # setpoints before any odometry: brakes (no_odometry)
rosbag play -q "$tmp/flight.bag" >"$tmp/play.log" 2>&1
# After the bag: odometry and depth go stale -> brakes, until the run ends itself.
status=0
wait $kestrel || { echo "loopback_test: kestrel run failed"; status=1; }
touch "$tmp/stop"
wait $checker || status=$?
grep -q 'inputs_silent' "$tmp/kestrel.log" ||
  { echo "loopback_test: the run did not end on the silent inputs"; status=1; }
echo "--- kestrel"; cat "$tmp/kestrel.log" | tail -25
echo "--- check"; cat "$tmp/check.log"
summary=$tmp/run/summary.json
[ -f "$summary" ] || { echo "loopback_test: no $summary"; exit 1; }
# The run's own counts: the brakes it logged and the frames it refused or took.
$py - "$summary" "$scenario" <<'EOF' || status=1
import json, sys
s = json.load(open(sys.argv[1])); scenario = sys.argv[2]
flat = {}
def walk(d, p=""):
    for k, v in d.items():
        if isinstance(v, dict): walk(v, p + k + ".")
        else: flat[p + k] = v
walk(s)
def get(key):
    for k, v in flat.items():
        if k.endswith(key): return v
    raise SystemExit("loopback_test: summary.json has no %s" % key)
fails = []
if get("ros.brake.no_odometry") <= 0: fails.append("no no_odometry brakes before the bag")
if get("ros.brake.stale_odometry") <= 0: fails.append("no stale_odometry brakes after the bag")
if get("ros.odometry_received") <= 0: fails.append("no odometry received")
if scenario == "mismatch":
    # Every frame refused: for the camera model, or (an image that overtook the first
    # CameraInfo) for having none yet.
    refused = get("ros.depth_intrinsics_mismatch") + get("ros.depth_no_camera_info")
    if refused != get("ros.depth_received") or get("ros.depth_intrinsics_mismatch") <= 0:
        fails.append("depth frames not all refused: %s of %s" % (refused, get("ros.depth_received")))
    if get("ros.depth_frames_forwarded") != 0: fails.append("depth forwarded despite the mismatch")
else:
    if get("ros.depth_frames_forwarded") <= 0: fails.append("no depth frame forwarded")
    if get("ros.depth_intrinsics_mismatch") != 0: fails.append("intrinsics mismatch counted")
print("loopback_test: summary: " + ", ".join("%s=%s" % (k, v) for k, v in sorted(flat.items()) if ".ros." in "." + k or k.startswith("ros.")))
for f in fails: print("loopback_test: FAIL: " + f)
sys.exit(1 if fails else 0)
EOF
if [ $record = 1 ]; then
  # The recorded bag, read by the real rosbag: every message the run took and published.
  $py - "$tmp/record.bag" "$summary" <<'EOF' || status=1
import json, sys, rosbag
counts = {}
with rosbag.Bag(sys.argv[1]) as bag:
    for topic, info in bag.get_type_and_topic_info().topics.items():
        counts[topic] = (info.msg_type, info.message_count)
s = json.load(open(sys.argv[2]))
flat = {}
def walk(d):
    for k, v in d.items():
        if isinstance(v, dict): walk(v)
        else: flat[k] = v
walk(s)
want = {"/mavros/setpoint_raw/local": ("mavros_msgs/PositionTarget", flat["ros.setpoints_published"]),
        "/mavros/local_position/odom": ("nav_msgs/Odometry", flat["ros.odometry_received"]),
        "/camera/depth/image_rect_raw": ("sensor_msgs/Image", flat["ros.depth_received"]),
        "/kestrel/horizon": ("nav_msgs/Path", flat["ros.paths_published"]),
        "/kestrel/markers": ("visualization_msgs/MarkerArray", flat["ros.markers_published"])}
fails = ["%s: %r in the bag, want %r" % (t, counts.get(t), w) for t, w in want.items() if counts.get(t) != w]
total = sum(c for _, c in counts.values())
if total != flat["ros.messages_recorded"]:
    fails.append("bag holds %d, run recorded %d" % (total, flat["ros.messages_recorded"]))
print("loopback_test: record.bag: " + ", ".join("%s %d" % (t, c) for t, (_, c) in sorted(counts.items())))
for f in fails: print("loopback_test: FAIL: record: " + f)
sys.exit(1 if fails else 0)
EOF
fi
exit $status
