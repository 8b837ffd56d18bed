#!/bin/sh
# A whole flight through the MAVLink link: Kestrel runs executive/examples/vehicle_mavlink.yaml
# in --clock real (HIL: the camera renders the scene from the state the link receives)
# against the stand-in autopilot (standin_autopilot.mjs, node-mavlink), both on 127.0.0.1.
# The stand-in flies the setpoints, streams ODOMETRY at 100 Hz + HEARTBEAT at 1 Hz, and
# fails if the vehicle touches a tree or Kestrel sends anything but HEARTBEAT and setpoints.
#
# Usage: vehicle_flight.sh KESTREL NODE_DIR SCHEDULE WORKDIR MODE
#   flight   reach the goal (Kestrel exit 0, stand-in exit 0)
#   silent   the stand-in goes silent at 2 s: a brake setpoint within 250 ms
#            (state_timeout_ms 100 + one 10 ms link period + slack), counted as stale_state
#   restart  the stand-in reboots at 2 s (300 ms silence, new socket, sequence and boot
#            time from zero): Kestrel counts the reboot, brakes, recovers and reaches
#   garbage  1 s of junk and truncated frames from 1.5 s: counted, and the flight reaches
#   attitude the link in output_mode attitude (SET_ATTITUDE_TARGET): reach the goal
set -u
KESTREL=$1
NODE_DIR=$2
SCHEDULE=$3
WORK=$4
MODE=$5
SCRIPT_DIR=$(cd "$(dirname "$0")" && pwd)
fail() { echo "vehicle flight ($MODE): FAIL: $*"; exit 1; }
[ -d "$NODE_DIR/node_modules/node-mavlink" ] || { echo "SKIP: node-mavlink not installed in $NODE_DIR (make node-deps)"; exit 77; }

rm -rf "$WORK"
mkdir -p "$WORK"
"$KESTREL" scene forest --seed 3 --length 25 -o "$WORK/course.yaml" > /dev/null || fail "kestrel scene"

# A free UDP port on 127.0.0.1 for Kestrel's end of the link.
PORT=$(node -e "const d=require('dgram').createSocket('udp4');d.bind(0,'127.0.0.1',()=>{console.log(d.address().port);d.close()})")
[ -n "$PORT" ] || fail "no free port"

case $MODE in
  flight) EXTRA="" ;;
  silent) EXTRA="--silent-at-s 2 --brake-within-ms 250" ;;
  restart) EXTRA="--restart-at-s 2" ;;
  garbage) EXTRA="--garbage-at-s 1.5" ;;
  attitude) EXTRA="" ;;
  *) fail "unknown mode $MODE" ;;
esac
# shellcheck disable=SC2086
node "$SCRIPT_DIR/standin_autopilot.mjs" "$NODE_DIR" --scene "$WORK/course.yaml" --kestrel-port "$PORT" \
  --result "$WORK/standin.json" --timeout-s 45 $EXTRA > "$WORK/standin.log" 2>&1 &
STANDIN=$!
trap 'kill "$STANDIN" 2> /dev/null' EXIT INT TERM

# The schedule is the N100's (4 cores); this test checks the link, not that timing, and
# runs on a shared 2-core host, where the 1 ms link deadline is missed when a camera frame
# releases beside it. So its copy tolerates misses instead of ending "degraded" (exit 1);
# the run's own outcome (reached, brake, ...) is what the test asserts.
cp "$SCHEDULE" "$WORK/schedule.yaml"
echo "limits: {max_deadline_misses: 1000000, max_skipped_releases: 1000000, min_job_fraction: 0.5}" \
  >> "$WORK/schedule.yaml"
SCHEDULE="$WORK/schedule.yaml"
RUN_ARGS=""
[ "$MODE" = silent ] && RUN_ARGS="--duration 5"
[ "$MODE" = attitude ] && RUN_ARGS="--set mavlink.output_mode=attitude"
# shellcheck disable=SC2086
"$KESTREL" run "$SCHEDULE" --scene "$WORK/course.yaml" --speed 4 --clock real --out "$WORK/run" \
  --set mavlink.udp_port="$PORT" --set mavlink.udp_bind_address=127.0.0.1 $RUN_ARGS -q > "$WORK/run.log" 2>&1
code=$?
wait "$STANDIN"
standin=$?
trap - EXIT INT TERM
cat "$WORK/run.log"
cat "$WORK/standin.log"
[ -s "$WORK/run/summary.json" ] || fail "no summary.json (kestrel exit $code)"
count() { sed -n "s/.*\"$1\": \([0-9.e+-]*\).*/\1/p" "$WORK/run/summary.json" | head -1; }
[ "$standin" -eq 0 ] || fail "the stand-in autopilot failed (exit $standin)"
grep -q '"collision": false' "$WORK/standin.json" || fail "the stand-in saw a collision"
case $MODE in
  flight | restart | garbage | attitude)
    [ "$code" -eq 0 ] || fail "kestrel exit $code (not reached)"
    grep -q '"outcome": "reached"' "$WORK/run/summary.json" || fail "outcome is not reached" ;;
  silent)
    [ "$code" -le 1 ] || fail "kestrel exit $code"
    [ "$(count mavlink_brake_events_stale_state)" -ge 1 ] || fail "no stale_state brake counted" ;;
esac
case $MODE in
  restart) [ "$(count mavlink_autopilot_reboots)" -ge 1 ] || fail "the reboot was not counted" ;;
  garbage)
    [ "$(count mavlink_junk_bytes)" -gt 1000 ] || fail "junk bytes not counted"
    [ "$(count mavlink_bad_crc_frames)" -ge 1 ] || fail "bad frames not counted" ;;
esac
echo "vehicle flight ($MODE): OK (latency state->setpoint median $(count mavlink_latency_state_to_setpoint_median_ms) ms, p99 $(count mavlink_latency_state_to_setpoint_p99_ms) ms over $(count mavlink_latency_samples) setpoints)"
