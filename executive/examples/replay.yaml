# Open-loop replay of a recorded depth + pose sequence (docs/replay.md):
#   kestrel replay SEQ        (a TUM RGB-D or 7-Scenes folder, or a ROS bag)
# The `sequence` player publishes the recorded depth frames and body states at their
# recorded times (the sim clock runs on the sequence's time: 0 = its first frame);
# perception and the MPC plan from them as in flight; nothing moves the vehicle, so every
# plan starts from where the recording was. The logger writes commands.csv and every
# horizon (horizons.csv); the timing table and budget verdict come from the run.
#
# Timing as in the forest flight: the player hands over the newest frame at the frame's
# start (deadline 1 ms), perception builds the KD-trees at 4 ms, the MPC plans at 8 ms
# (deadline 25 ms: its budget).
name: replay
clock: sim
workers: 1
duration_s: 36000     # an upper bound: the player ends the run after the last frame
shared_params:
  speed_mps: 2.0          # desired speed of the plans (the paper's 2..12)
  vehicle_radius_m: 0.1   # body sphere
tasks:
  - name: player
    plugin: sequence
    rate_hz: 30
    offset_ms: 0
    deadline_ms: 1
    priority: 10
    params: {}
  - name: perception
    plugin: perception
    rate_hz: 30
    offset_ms: 4
    deadline_ms: 4
    priority: 5
    params: {}
  - name: mpc
    plugin: mpc
    rate_hz: 30
    offset_ms: 8
    deadline_ms: 25
    priority: 5
    params:
      # Open loop: the vehicle never moves as commanded, so "no progress toward the goal"
      # says nothing about the planner; the stuck escape would only add its own plans.
      escape_enabled: false
  - name: logger
    plugin: logger
    rate_hz: 30
    offset_ms: 1
    deadline_ms: 1
    priority: 0
    params:
      horizon_every_n: 1   # every plan's horizon (the replay's checks read them all)
channels:
  - {from: player.depth, to: perception.depth, kind: latest}
  - {from: player.goal, to: mpc.goal, kind: latest}
  - {from: player.state, to: mpc.state, kind: latest}
  - {from: perception.obstacles, to: mpc.obstacles, kind: latest}
  - {from: player.state, to: logger.true_state, kind: fifo, capacity: 16}
  - {from: mpc.command, to: logger.command, kind: fifo, capacity: 8}
  - {from: mpc.status, to: logger.status, kind: fifo, capacity: 8}
  - {from: mpc.horizon, to: logger.horizon, kind: fifo, capacity: 8}
  # points.bin, and depth.bin with --set logger.depth_every_n=N (docs/file-formats.md).
  - {from: perception.obstacles, to: logger.obstacles, kind: latest}
  - {from: player.depth, to: logger.depth, kind: latest}
