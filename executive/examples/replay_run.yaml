# Open-loop replay of a `kestrel run` folder (docs/replay.md):
#   kestrel replay runs/forest      (kestrel replay picks this schedule for a run folder)
# A run folder stores no depth images: the `sequence` player publishes the recorded true
# states (trajectory.csv) at their recorded times, the simulated camera renders depth
# again from the folder's scene.yaml at those poses (shared scene_file, set by kestrel
# replay; noise none), and perception and the MPC plan from them. The goal is the scene's.
# Nothing moves the vehicle: each plan starts from where the flight was.
#
# Timing as in the forest flight: the player hands over the newest state at the frame's
# start (deadline 1 ms), the camera renders at 1 ms (deadline 3 ms), perception at 4 ms,
# the MPC at 8 ms (deadline 25 ms).
name: replay_run
clock: sim
workers: 1
duration_s: 36000     # an upper bound: the player ends the run after the last frame
shared_params:
  scene_file: ""          # the run folder's scene.yaml (kestrel replay sets it)
  speed_mps: 2.0          # desired speed of the plans; kestrel replay takes the run's own
  seed: 1
  noise: none
  vehicle_radius_m: 0.1   # body sphere
tasks:
  - name: player
    plugin: sequence
    rate_hz: 30
    offset_ms: 0
    deadline_ms: 1
    priority: 10
    params: {}
  - name: camera
    plugin: camera
    rate_hz: 30
    offset_ms: 1
    deadline_ms: 3
    priority: 5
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
  - {from: player.state, to: camera.state, kind: latest}
  - {from: camera.depth, to: perception.depth, kind: latest}
  - {from: player.state, to: mpc.state, kind: latest}
  - {from: perception.obstacles, to: mpc.obstacles, kind: latest}
  - {from: player.state, to: logger.true_state, kind: fifo, capacity: 16}
  - {from: mpc.command, to: logger.command, kind: fifo, capacity: 8}
  - {from: mpc.status, to: logger.status, kind: fifo, capacity: 8}
  - {from: mpc.horizon, to: logger.horizon, kind: fifo, capacity: 8}
  # points.bin, and depth.bin with --set logger.depth_every_n=N (docs/file-formats.md).
  - {from: perception.obstacles, to: logger.obstacles, kind: latest}
  - {from: camera.depth, to: logger.depth, kind: latest}
