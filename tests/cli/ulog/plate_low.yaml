# The same plate with its underside at 1.5 m: the hop to 2.16 m goes into it
# (tests/cli/ulog/verify_ulog.sh computes when, from the logged samples).
name: ulog_plate_low
start: [0, 0, 1]
goal: [0, 0, 2]
ground_plane: false
obstacles:
  - {type: box, center: [0, 0, 2.0], size: [4, 4, 1], name: plate}
