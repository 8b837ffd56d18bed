# A plate 2.5 m above the origin of sample_px4_events.ulg, a vertical hop to 2.16 m (ENU):
# clear by 2.5 - 2.16 - 0.1 (radius) m. No ground plane: the log's frame has the vehicle at
# z = -0.42 m after landing (tests/cli/ulog/verify_ulog.sh).
name: ulog_plate_above
start: [0, 0, 1]
goal: [0, 0, 2]
ground_plane: false
obstacles:
  - {type: box, center: [0, 0, 3.0], size: [4, 4, 1], name: plate}
