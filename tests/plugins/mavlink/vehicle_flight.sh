#!/bin/sh
# A whole flight through the MAVLink link: Kestrel runs executive/examples/vehicle_mavlink.yaml
# in --clock real (HIL: the camera renders the scene from the state the link receives)
# against the stand-in autopilot (standin_autopilot.mjs, node-mavlink), both on 127.0.0.1.
# The stand-in flies the setpoints, streams ODOMETRY at 100 Hz + HEARTBEAT at 1 Hz, and
# fails if the vehicle touches a tree or Kestrel sends anything but HEARTBEAT and setpoints.
#
# Usage: vehicle_flight.sh KESTREL NODE_DIR SCHEDULE WORKDIR MODE
# (the stand-in's fault times count from Kestrel's first setpoint)
#   flight   reach the goal (Kestrel exit 0, stand-in exit 0)
#   silent   the stand-in goes silent at 1.5 s: a brake setpoint within 250 ms
#            (state_timeout_ms 100 + one 3.3 ms link period + slack), counted as
#            stale_state, then link_lost
#   restart  the stand-in reboots at 2 s (300 ms silence, new socket, sequence and boot
#            time from zero): Kestrel counts the reboot, brakes, recovers and reaches
#   garbage  1 s of junk and truncated frames from 1.5 s, and a NaN ODOMETRY every 100 ms of
#            it: counted (junk, bad CRC, unknown, NaN dropped), and the flight reaches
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
  silent) EXTRA="--silent-at-s 1.5 --brake-within-ms 250" ;;
  restart) EXTRA="--restart-at-s 2" ;;
  garbage) EXTRA="--garbage-at-s 1.5" ;;
  attitude) EXTRA="" ;;
  *) fail "unknown mode $MODE" ;;
esac
# The stand-in is the autopilot, a computer of its own: where the process may, it runs at
# SCHED_FIFO 60 (below Kestrel's workers) so that the host's other load does not delay the
# states it streams or the setpoints it stamps (the latency is measured on its clock).
RT=""
chrt -f 60 true 2> /dev/null && RT="chrt -f 60"
# shellcheck disable=SC2086
$RT node "$SCRIPT_DIR/standin_autopilot.mjs" "$NODE_DIR" --scene "$WORK/course.yaml" --kestrel-port "$PORT" \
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
[ "$MODE" = silent ] && RUN_ARGS="--duration 6"
[ "$MODE" = attitude ] && RUN_ARGS="--set mavlink.output_mode=attitude"
# shellcheck disable=SC2086
"$KESTREL" run "$SCHEDULE" --scene "$WORK/course.yaml" --speed 4 --clock real --out "$WORK/run" \
  --set mavlink.udp_port="$PORT" --set mavlink.udp_bind_address=127.0.0.1 $RUN_ARGS > "$WORK/run.log" 2>&1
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
# The link's counts: in summary.json, and the same numbers on the console report's
# "kestrel: mavlink:" line.
standin() { node -e "console.log(require('$WORK/standin.json').$1)"; }
states=$(count mavlink_states_received)
sent=$(count mavlink_setpoints_sent)
[ "${sent:-0}" -gt 0 ] || fail "no setpoint counted as sent"
grep -q "^kestrel: mavlink: $states states in, $sent setpoints sent" "$WORK/run.log" \
  || fail "the console report has no 'kestrel: mavlink:' line with $states states, $sent setpoints"
for key in unknown_frames bad_crc_frames junk_bytes nonfinite_dropped autopilot_reboots \
  brake_events_stale_state brake_events_link_lost brake_events_no_depth; do
  [ -n "$(count mavlink_$key)" ] || fail "summary.json has no mavlink_$key"
done
case $MODE in
  flight | garbage | attitude)
    # 127.0.0.1 loses nothing: every setpoint sent arrived at the stand-in.
    [ "$sent" -eq "$(standin setpoints)" ] \
      || fail "$sent setpoints counted as sent, the stand-in received $(standin setpoints)" ;;
esac
case $MODE in
  silent)
    # Silent 1.5 s after the first setpoint (about 2 s into the 6 s run): stale state
    # 100 ms later, the link lost 1.5 s after the last HEARTBEAT (1 Hz).
    [ "$(count mavlink_brake_events_link_lost)" -ge 1 ] || fail "no link_lost brake counted" ;;
  restart)
    [ "$(count mavlink_autopilot_reboots)" -ge 1 ] || fail "the reboot was not counted"
    [ "$(count mavlink_brake_events_autopilot_reboot)" -ge 1 ] || fail "no reboot brake counted" ;;
  garbage)
    [ "$(count mavlink_junk_bytes)" -gt 1000 ] || fail "junk bytes not counted"
    [ "$(count mavlink_bad_crc_frames)" -ge 1 ] || fail "bad frames not counted"
    [ "$(count mavlink_unknown_frames)" -ge 1 ] || fail "unknown frames not counted"
    nan=$(standin nan_states_sent)
    [ "$(count mavlink_nonfinite_dropped)" -eq "$nan" ] \
      || fail "$(count mavlink_nonfinite_dropped) NaN states counted, the stand-in sent $nan"
    [ "$(count mavlink_brake_events_nonfinite_input)" -ge 1 ] || fail "no nonfinite_input brake counted" ;;
esac
standin_latency=$(node -e "const l = require('$WORK/standin.json').latency_state_to_setpoint_ms;
  console.log(l ? 'median ' + l.median.toFixed(1) + ' ms, p99 ' + l.p99.toFixed(1) + ' ms over ' + l.samples : 'none')")
echo "vehicle flight ($MODE): OK (state->setpoint latency, stand-in's clock: ${standin_latency:-none}; link's receive->send: median $(count mavlink_latency_state_to_setpoint_median_ms) ms, p99 $(count mavlink_latency_state_to_setpoint_p99_ms) ms over $(count mavlink_latency_samples) setpoints; load $(cut -d' ' -f1 /proc/loadavg))"
