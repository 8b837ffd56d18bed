#!/usr/bin/python3
"""Subscribes to what Kestrel's `ros` task publishes and checks it (tests/plugins/ros/loopback_test.sh).

An independent reader: the setpoint is taken as raw bytes (rospy.AnyMsg) and decoded here from
the field list of mavros_msgs/PositionTarget (no generated class of ours), so a wrong layout,
type or md5sum on our side fails. Path and MarkerArray use the Debian python3 message classes.

Writes nothing to the repo; prints one line per failed check and exits 1 on any.
  check_topics.py --until-file F --result R [--expect-tracking]
It records until F exists (the test touches it after `rosbag play` ends + a grace time), then
judges. The bag's end is the last odometry message seen on the odometry topic.
"""
import argparse
import json
import math
import os
import struct
import sys
import time

import rospy
from nav_msgs.msg import Odometry, Path
from visualization_msgs.msg import MarkerArray

MAVROS_POSITION_TARGET_MD5 = "dedb0081aaf8cb20209737746bb49117"  # MAVROS's published md5sum
TRACK_MASK = 2048   # position + velocity + acceleration + yaw (only yaw_rate ignored)
BRAKE_MASK = 2503   # velocity (zero) + yaw: position (7), acceleration (448), yaw_rate (2048) ignored


def decode_position_target(buf):
    """mavros_msgs/PositionTarget from its serialised bytes (ROS 1 wire format, little endian)."""
    seq, sec, nsec, n = struct.unpack_from("<IIII", buf, 0)
    off = 16
    frame_id = buf[off:off + n].decode()
    off += n
    coordinate_frame, type_mask = struct.unpack_from("<BH", buf, off)
    off += 3
    vals = struct.unpack_from("<9d2f", buf, off)
    off += 9 * 8 + 2 * 4
    if off != len(buf):
        raise ValueError("PositionTarget: %d bytes left over" % (len(buf) - off))
    return dict(seq=seq, stamp=sec + nsec * 1e-9, frame_id=frame_id,
                coordinate_frame=coordinate_frame, type_mask=type_mask,
                position=vals[0:3], velocity=vals[3:6], accel=vals[6:9], yaw=vals[9],
                yaw_rate=vals[10])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--until-file", required=True)
    ap.add_argument("--result", required=True)
    ap.add_argument("--setpoint-topic", default="/mavros/setpoint_raw/local")
    ap.add_argument("--odometry-topic", default="/mavros/local_position/odom")
    ap.add_argument("--expect-tracking", action="store_true",
                    help="require tracking setpoints while the bag plays")
    ap.add_argument("--expect-points", action="store_true",
                    help="require obstacle points in the markers (perception took the frames)")
    ap.add_argument("--expect-no-tracking", action="store_true",
                    help="require that every setpoint is a brake (the inputs are refused)")
    # Kestrel sees the last odometry when its own ROS thread takes it, which on a loaded
    # machine can be well after this checker did: a loose bound, plus the last 10 setpoints.
    ap.add_argument("--brake-within-s", type=float, default=1.0,
                    help="every setpoint this long after the bag's last odometry is a brake")
    args = ap.parse_args()

    rospy.init_node("kestrel_checker", anonymous=True, disable_signals=True)
    setpoints, paths, markers, odoms, headers = [], [], [], [], {}

    def on_setpoint(m):
        headers.setdefault("setpoint", dict(m._connection_header))
        setpoints.append((time.monotonic(), decode_position_target(m._buff)))

    def on_path(m):
        headers.setdefault("path", dict(m._connection_header))
        paths.append((time.monotonic(), m))

    def on_markers(m):
        headers.setdefault("markers", dict(m._connection_header))
        markers.append((time.monotonic(), m))

    rospy.Subscriber(args.setpoint_topic, rospy.AnyMsg, on_setpoint, tcp_nodelay=True)
    rospy.Subscriber("/kestrel/horizon", Path, on_path)
    rospy.Subscriber("/kestrel/markers", MarkerArray, on_markers)
    rospy.Subscriber(args.odometry_topic, Odometry,
                     lambda m: odoms.append((time.monotonic(), m)), tcp_nodelay=True)
    open(args.result + ".ready", "w").close()
    while not os.path.exists(args.until_file):
        time.sleep(0.02)
    rospy.signal_shutdown("done")

    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    check(len(setpoints) > 10, "setpoints received: %d (want > 10)" % len(setpoints))
    sp_header = headers.get("setpoint", {})
    check(sp_header.get("md5sum") == MAVROS_POSITION_TARGET_MD5,
          "setpoint md5sum %s != MAVROS's %s" % (sp_header.get("md5sum"), MAVROS_POSITION_TARGET_MD5))
    check(sp_header.get("type") == "mavros_msgs/PositionTarget",
          "setpoint type %s" % sp_header.get("type"))
    for name, cls in (("path", Path), ("markers", MarkerArray)):
        if name in headers:
            check(headers[name].get("md5sum") == cls._md5sum,
                  "%s md5sum %s != %s" % (name, headers[name].get("md5sum"), cls._md5sum))

    if len(setpoints) >= 2:
        span = setpoints[-1][0] - setpoints[0][0]
        rate = (len(setpoints) - 1) / span if span > 0 else 0.0
        # Nominal 30 Hz (one per ros job). The lower bound is loose: on a loaded shared machine
        # the executive skips releases; PX4 itself leaves offboard only below 2 Hz.
        check(10.0 <= rate <= 40.0, "setpoint rate %.1f Hz (want 10..40, nominal 30)" % rate)
    else:
        rate = 0.0
    for _, s in setpoints:
        check(s["frame_id"] == "map", "setpoint frame_id '%s' (want map)" % s["frame_id"])
        check(s["coordinate_frame"] == 1, "coordinate_frame %d (want 1)" % s["coordinate_frame"])
        check(s["type_mask"] in (TRACK_MASK, BRAKE_MASK), "type_mask %d" % s["type_mask"])
        vals = list(s["position"]) + list(s["velocity"]) + list(s["accel"]) + [s["yaw"]]
        check(all(math.isfinite(v) for v in vals), "non-finite setpoint %r" % (s,))
        if s["type_mask"] == BRAKE_MASK:
            check(s["velocity"] == (0.0, 0.0, 0.0), "brake with velocity %r" % (s["velocity"],))
    seqs = [s["seq"] for _, s in setpoints]
    check(seqs == sorted(seqs), "setpoint header.seq not increasing")

    tracking = brakes_after = late = 0
    if odoms:
        bag_start, bag_end = odoms[0][0], odoms[-1][0]
        during = [s for t, s in setpoints if bag_start + 0.3 <= t <= bag_end]
        tracking = sum(1 for s in during if s["type_mask"] == TRACK_MASK)
        after = [s for t, s in setpoints if t > bag_end + args.brake_within_s]
        brakes_after = sum(1 for s in after if s["type_mask"] == BRAKE_MASK)
        late = len(after) - brakes_after
        check(len(after) >= 10, "setpoints after the bag stopped: %d (want >= 10)" % len(after))
        check(all(s["type_mask"] == BRAKE_MASK for _, s in setpoints[-10:]),
              "the last 10 setpoints are not all brakes")
        check(late == 0, "%d tracking setpoints more than %.2f s after the bag stopped"
              % (late, args.brake_within_s))
        before = [s for t, s in setpoints if t < bag_start]
        check(all(s["type_mask"] == BRAKE_MASK for s in before), "tracking before any odometry")
        if args.expect_tracking:
            check(tracking > 0, "no tracking setpoint while the bag played (%d setpoints)" % len(during))
        if args.expect_no_tracking:
            check(tracking == 0 and all(s["type_mask"] == BRAKE_MASK for _, s in setpoints),
                  "tracking setpoints although every input should have been refused")
        # Tracking setpoints: position near the vehicle (the plan's first step), finite.
        last_pos = odoms[-1][1].pose.pose.position
        for t, s in setpoints:
            if s["type_mask"] == TRACK_MASK and bag_start <= t <= bag_end:
                d = math.dist(s["position"], (last_pos.x, last_pos.y, last_pos.z))
                check(d < 2.0, "tracking setpoint %.2f m from the vehicle" % d)
    else:
        failures.append("no odometry seen: the bag did not play")

    if args.expect_tracking:
        check(len(paths) > 0, "no nav_msgs/Path of the horizon")
    for _, p in paths:
        check(p.header.frame_id == "map", "path frame_id '%s'" % p.header.frame_id)
        check(len(p.poses) >= 2, "path with %d poses" % len(p.poses))
        check(all(math.isfinite(q.pose.position.x) and math.isfinite(q.pose.position.y) and
                  math.isfinite(q.pose.position.z) for q in p.poses), "non-finite path")
    check(len(markers) > 0, "no MarkerArray")
    points = 0
    for _, m in markers:
        ns = [k.ns for k in m.markers]
        check(ns == ["obstacles", "edges", "vehicle"], "marker namespaces %r" % ns)
        for k in m.markers:
            check(k.header.frame_id == "map", "marker frame_id '%s'" % k.header.frame_id)
            check(all(math.isfinite(q.x) and math.isfinite(q.y) and math.isfinite(q.z)
                      for q in k.points), "non-finite marker point")
        points = max(points, len(m.markers[0].points) if m.markers else 0)
        sphere = m.markers[2] if len(m.markers) == 3 else None
        if sphere is not None:
            check(abs(sphere.scale.x - 0.2) < 1e-9, "vehicle sphere diameter %.3f" % sphere.scale.x)
    if args.expect_tracking or args.expect_points:
        check(points > 0, "no obstacle points in the markers")

    result = dict(setpoints=len(setpoints), setpoint_rate_hz=round(rate, 2), tracking=tracking,
                  brakes_after_bag=brakes_after, paths=len(paths), markers=len(markers),
                  max_obstacle_marker_points=points, odometry_seen=len(odoms),
                  failures=failures)
    with open(args.result, "w") as f:
        json.dump(result, f, indent=1)
    for what in failures[:20]:
        print("check_topics: FAIL: " + what)
    print("check_topics: " + json.dumps({k: v for k, v in result.items() if k != "failures"}))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
